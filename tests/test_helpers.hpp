#pragma once
// Shared test utilities.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "mpc/qp/qp.hpp"

namespace mpc::test {

inline std::string source_path(const std::string& rel) { return std::string(MPC_SOURCE_DIR) + "/" + rel; }

/// The Maros–Meszaros problems the tests solve, copied from the full set with their rows of
/// optima.csv and osqp_baseline.csv (tests/data/maros_meszaros/README.md).
inline std::string maros_meszaros_dir() { return source_path("tests/data/maros_meszaros"); }

/// A fresh empty folder under the system temporary directory, removed at scope exit.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& prefix = "mpcstudio_test") {
    static std::atomic<int> counter{0};
    path = std::filesystem::temp_directory_path() /
           (prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path / name).string(); }
  /// Writes `text` (bytes as given) to the file `name` in the folder; returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
    return file(name);
  }
};

/// While it lives, files this process writes may grow to `bytes` at most: a write past that fails
/// with EFBIG (SIGXFSZ is ignored), as on a failing or full disk. Restores both when it ends.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) : old_handler_(::signal(SIGXFSZ, SIG_IGN)) {
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit small = old_;
    small.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &small);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    ::signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
  void (*old_handler_)(int);
};

/// Random convex QP: P = MᵀM + δI (upper triangle, sparse with density), A random sparse,
/// bounds around A x_feasible so the problem is feasible. Some rows are equalities.
Qp random_qp(int n, int m, unsigned seed, double density = 0.3, double equality_fraction = 0.0);

}  // namespace mpc::test
