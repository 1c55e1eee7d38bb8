#pragma once
// File helpers shared by every writer.
#include <string>

namespace mpc {

/// Write `content` to `path` atomically: a temporary file in the same folder
/// ("<path>.tmp.<pid>.<unique>"), written, fsync'ed, then renamed over the target (the folder
/// is fsync'ed after). A replaced file keeps its permissions; a new one gets 0666 & ~umask.
/// Throws InputError(path, "cannot write (<step>): <strerror>") on failure; the temporary is
/// removed and the old file survives unchanged. A symbolic link is followed: the file it names is
/// replaced and the link kept. A directory, device, FIFO or socket at `path` is refused
/// ("cannot write: it is a device; name a regular file") and left untouched.
void write_file_atomic(const std::string& path, const std::string& content);
/// What is at `path` when it is not a regular file: "a directory", "a device", "a FIFO (named
/// pipe)" or "a socket"; nullptr for a regular file or when nothing is there. Symbolic links are
/// followed.
const char* special_file_kind(const std::string& path);
/// Files read_file reads at most (sessions, logs, matrices): 1 GiB.
inline constexpr unsigned long long kMaxReadFileBytes = 1ull << 30;
/// The whole file, bytes as they are. Throws InputError(path, "cannot open: <strerror>") (or
/// "cannot read: ...") if the file cannot be read. Only regular files up to kMaxReadFileBytes
/// are read: a FIFO, device or socket (/dev/zero, a pipe with no writer) is refused at once.
std::string read_file(const std::string& path);

}  // namespace mpc
