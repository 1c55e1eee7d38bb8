// Atomic file writes and whole-file reads (see mpc/io.hpp).
#include "mpc/common/io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include "mpc/common/error.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here assigning "." to a std::string.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace mpc {
namespace {

std::string errno_text(int err) { return std::strerror(err); }

/// Closes a descriptor on scope exit unless released.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  /// Closes now and reports the close error (0 on success).
  int close_now() {
    int err = 0;
    if (fd_ >= 0 && ::close(fd_) != 0) err = errno;
    fd_ = -1;
    return err;
  }

 private:
  int fd_;
};

/// Writes the whole buffer, retrying partial writes and EINTR. Returns 0 or errno.
int write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

/// A name next to `path` that no other writer (thread or process) uses at the same time.
std::string temp_name(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  static const unsigned long salt = std::random_device{}();
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(salt) + "." +
         std::to_string(counter.fetch_add(1));
}

}  // namespace

namespace {

/// The file a path names for writing: itself, or the file a chain of symbolic links ends at
/// (so replacing it keeps the links), resolved against each link's folder.
std::string write_target(const std::string& path) {
  std::string target = path;
  for (int depth = 0; depth < 40; ++depth) {
    std::error_code ec;
    if (!std::filesystem::is_symlink(target, ec)) return target;
    const std::filesystem::path link = std::filesystem::read_symlink(target, ec);
    if (ec) return target;
    target = link.is_absolute() ? link.string() : (std::filesystem::path(target).parent_path() / link).string();
  }
  throw InputError(path, "cannot write: too many levels of symbolic links");
}

/// What a non-regular file is, for the refusal.
const char* special_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  return nullptr;
}

}  // namespace

const char* special_file_kind(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? special_kind(st.st_mode) : nullptr;
}

void write_file_atomic(const std::string& requested, const std::string& content) {
  if (requested.empty()) throw InputError(requested, "cannot write: empty file name");
  const std::string path = write_target(requested);
  const auto fail = [&](const std::string& what, int err) {
    throw InputError(requested, "cannot write (" + what + "): " + errno_text(err));
  };

  // Keep the permissions of a file being replaced; a new file gets 0666 minus the umask. Only
  // regular files are replaced: a device, a FIFO or a directory is refused, never renamed over.
  struct stat old_stat {};
  const bool replacing = ::stat(path.c_str(), &old_stat) == 0;
  if (replacing) {
    if (const char* kind = special_kind(old_stat.st_mode))
      throw InputError(requested, std::string("cannot write: it is ") + kind + "; name a regular file");
  }

  std::string tmp;
  int fd = -1;
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    tmp = temp_name(path);
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) fail("creating a temporary file in the same folder", errno);
  }
  if (fd < 0) fail("creating a temporary file in the same folder", EEXIST);

  Fd file(fd);
  const auto fail_and_remove = [&](const std::string& what, int err) {
    file.close_now();
    ::unlink(tmp.c_str());
    fail(what, err);
  };
  if (replacing && ::fchmod(file.get(), old_stat.st_mode & 07777) != 0) fail_and_remove("setting permissions", errno);
  if (int err = write_all(file.get(), content.data(), content.size())) fail_and_remove("writing", err);
  if (::fsync(file.get()) != 0) fail_and_remove("flushing to disk", errno);
  if (int err = file.close_now()) {
    ::unlink(tmp.c_str());
    fail("closing", err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail("renaming the temporary file over it", err);
  }

  // Make the rename itself durable. Best effort: the new content is already in place.
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

std::string read_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO with no writer must not wait; only regular files are read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(path, "cannot open: " + errno_text(errno));
  Fd file(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(path, "cannot open: " + errno_text(errno));
  if (S_ISDIR(st.st_mode)) throw InputError(path, "cannot open: it is a directory");
  if (const char* kind = special_kind(st.st_mode))
    throw InputError(path, std::string("cannot read: it is ") + kind + "; name a regular file");
  if (static_cast<unsigned long long>(st.st_size) > kMaxReadFileBytes) {
    throw InputError(path, "cannot read: the file has " + std::to_string(st.st_size) + " bytes; the limit is " +
                               std::to_string(kMaxReadFileBytes) + " (1 GiB)");
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);

  std::string content;
  if (S_ISREG(st.st_mode) && st.st_size > 0) content.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, "cannot read: " + errno_text(errno));
    }
    if (n == 0) break;
    content.append(buffer, static_cast<std::size_t>(n));
  }
  return content;
}

}  // namespace mpc
