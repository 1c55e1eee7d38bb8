// Runs a shipped session through the installed engine and prints its metrics as JSON
// (the same as `mpcstudio-headless run SESSION --json`).
#include <iostream>

#include "mpc/session/build_scenario.hpp"

int main(int argc, char** argv) {
  const std::string session = argc > 1 ? argv[1] : SESSIONS_DIR "/tumbller_sine.yaml";
  const mpc::RunResult run = mpc::run_session(mpc::load_session(session));
  std::cout << mpc::metrics_to_json(run.metrics) << "\n";
}
