#pragma once
// The engine never prints. It reports through a sink the front-end installs:
// the GUI shows messages in a panel, the CLI writes them to stderr.
#include <functional>
#include <string>

namespace mpc {

enum class LogLevel { info, warning, error };

using LogSink = std::function<void(LogLevel, const std::string&)>;

/// Install a sink (nullptr restores the default, which drops messages).
void set_log_sink(LogSink sink);
void log(LogLevel level, const std::string& message);
inline void log_info(const std::string& m) { log(LogLevel::info, m); }
inline void log_warning(const std::string& m) { log(LogLevel::warning, m); }

}  // namespace mpc
