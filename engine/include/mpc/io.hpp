#pragma once
// File helpers shared by every writer.
#include <string>

namespace mpc {

/// Write `content` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over the target. Throws InputError(path, reason) on failure; the old file survives.
void write_file_atomic(const std::string& path, const std::string& content);
/// Throws InputError(path, reason) if the file cannot be read.
std::string read_file(const std::string& path);

}  // namespace mpc
