#include "run_control.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "mpc/common/io.hpp"

namespace mpc::cli {

namespace {

std::atomic<bool> g_interrupted{false};
struct sigaction g_previous {};

extern "C" void on_sigint(int) {
  g_interrupted.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl+C ends the process at once
}

/// "label: step k of n (p %)" on stderr, at most twice a second: redrawn in place on a
/// terminal (from the first second on), or as whole lines (from the first call on).
class ProgressLine {
 public:
  ProgressLine(std::string label, bool lines) : label_(std::move(label)), lines_(lines) {}
  ~ProgressLine() {
    if (drawn_ && !lines_) std::fputs("\r\033[K", stderr);  // leave the terminal clean for what follows
  }
  void update(int done, int total) {
    const auto now = Clock::now();
    if (!lines_ && now - start_ < std::chrono::seconds(1)) return;
    if (drawn_ && now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    drawn_ = true;
    std::fprintf(stderr, "%s%s: step %d of %d (%.0f %%), Ctrl+C stops and keeps the steps done%s",
                 lines_ ? "" : "\r\033[K", label_.c_str(), done, total, 100.0 * done / total, lines_ ? "\n" : "");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  bool lines_ = false;
  Clock::time_point start_ = Clock::now(), last_{};
  bool drawn_ = false;
};

}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_previous);
}

InterruptGuard::~InterruptGuard() { sigaction(SIGINT, &g_previous, nullptr); }

bool InterruptGuard::interrupted() const { return g_interrupted.load(); }

RunControl InterruptGuard::control(const std::string& label, bool progress_lines) const {
  RunControl c;
  c.stop = &g_interrupted;
  if (progress_lines || isatty(STDERR_FILENO)) {
    auto line = std::make_shared<ProgressLine>(label, progress_lines);
    c.progress = [line](int done, int total) { line->update(done, total); };
    c.progress_every = 16;
  }
  return c;
}

void write_output(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::cout << text << std::flush;
  } else {
    write_file_atomic(path, text);
  }
}

}  // namespace mpc::cli
