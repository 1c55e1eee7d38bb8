#pragma once
// The exit codes of mpcstudio-headless (README "Limits and exit codes").
namespace mpc::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,      // an unexpected failure (a bug: please report it with the session)
  kExitBadInput = 2,      // bad input: the message names the key, column or argument and the fix
  kExitRunFailed = 3,     // the run completed but failed: the controller (diverged or failed solves), a
                          // testset problem that did not load, a bench --qp-dir step not solved
  kExitBusy = 4,          // a resource was busy (a locked store); the results were kept, retry later
  kExitInterrupted = 130  // stopped by Ctrl+C (SIGINT); what was done so far was written
};

}  // namespace mpc::cli
