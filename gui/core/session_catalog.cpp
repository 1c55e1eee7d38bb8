// Shipped sessions for the pickers: finding the folder, reading each file's model, grouping.
#include "session_catalog.hpp"

#include <algorithm>
#include <filesystem>

#include "mpc/common/io.hpp"
#include "mpc/model/robot_model.hpp"
#include "mpc/models/builtin.hpp"
#include "mpc/session/session.hpp"

#ifndef MPCSTUDIO_SOURCE_DIR
#define MPCSTUDIO_SOURCE_DIR ""
#endif
#ifndef MPCSTUDIO_SESSIONS_FROM_BINDIR
#define MPCSTUDIO_SESSIONS_FROM_BINDIR "../share/mpcstudio/sessions"
#endif

namespace mpc::gui {

namespace fs = std::filesystem;

namespace {

/// model.name of a session file that load_session refused (a model not registered yet, a bad
/// value elsewhere); "" when the file cannot be read or the YAML itself does not parse.
std::string model_name_of(const std::string& path) {
  try {
    return read_session_label(read_file(path)).model;
  } catch (const std::exception&) {
    return "";
  }
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec1, ec2;
  const fs::path ca = fs::weakly_canonical(a, ec1), cb = fs::weakly_canonical(b, ec2);
  if (ec1 || ec2) return a == b;
  return ca == cb;
}

}  // namespace

std::vector<ModelGroup> group_sessions(const std::vector<SessionEntry>& entries,
                                       const std::vector<std::string>& model_names) {
  std::vector<ModelGroup> groups;
  const ModelRegistry& registry = builtin_models();
  for (const std::string& name : model_names) {
    ModelGroup g;
    g.model = name;
    const RobotModel* robot = registry.find(name);
    g.title = robot != nullptr && !robot->title.empty() ? robot->title : name;
    g.default_file = robot != nullptr ? robot->default_session : std::string();
    groups.push_back(std::move(g));
  }
  ModelGroup other;
  other.title = "Other sessions (models written in the session)";
  for (const SessionEntry& e : entries) {
    const auto it = std::find_if(groups.begin(), groups.end(), [&](const ModelGroup& g) { return g.model == e.model; });
    (it != groups.end() ? it->sessions : other.sessions).push_back(e);
  }
  if (!other.sessions.empty()) groups.push_back(std::move(other));
  for (ModelGroup& g : groups) {
    std::stable_sort(g.sessions.begin(), g.sessions.end(),
                     [](const SessionEntry& a, const SessionEntry& b) { return a.file < b.file; });
    for (std::size_t i = 0; i < g.sessions.size(); ++i)
      if (!g.default_file.empty() && g.sessions[i].file == g.default_file) g.default_index = static_cast<int>(i);
  }
  return groups;
}

std::vector<SessionEntry> scan_sessions(const std::string& dir) {
  std::vector<SessionEntry> out;
  std::error_code ec;
  if (dir.empty() || !fs::is_directory(dir, ec)) return out;
  for (const fs::directory_entry& de : fs::directory_iterator(dir, ec)) {
    if (!de.is_regular_file(ec) || de.path().extension() != ".yaml") continue;
    SessionEntry e;
    e.path = de.path().string();
    e.file = de.path().filename().string();
    try {
      const Session s = load_session(e.path);
      e.name = s.name.empty() ? de.path().stem().string() : s.name;
      e.model = s.model;
      e.description = s.description;
    } catch (const std::exception& ex) {
      e.name = de.path().stem().string();
      e.model = model_name_of(e.path);
      e.error = ex.what();
    }
    out.push_back(std::move(e));
  }
  std::sort(out.begin(), out.end(), [](const SessionEntry& a, const SessionEntry& b) { return a.file < b.file; });
  return out;
}

std::string find_sessions_dir(const std::string& exe_path) {
  std::error_code ec;
  if (fs::is_directory("sessions", ec)) return "sessions";
  fs::path dir = fs::read_symlink(exe_path, ec);
  if (ec) {
    ec.clear();
    dir = fs::path(exe_path);
  }
  dir = dir.parent_path();
  // An installed executable: <prefix>/bin/../share/mpcstudio/sessions.
  const fs::path installed = (dir / MPCSTUDIO_SESSIONS_FROM_BINDIR).lexically_normal();
  if (!dir.empty() && fs::is_directory(installed, ec)) return installed.string();
  for (int up = 0; up < 5 && !dir.empty(); ++up, dir = dir.parent_path()) {
    if (fs::is_directory(dir / "sessions", ec)) return (dir / "sessions").string();
    if (dir == dir.parent_path()) break;
  }
  const fs::path src = fs::path(MPCSTUDIO_SOURCE_DIR) / "sessions";
  if (!std::string(MPCSTUDIO_SOURCE_DIR).empty() && fs::is_directory(src, ec)) return src.string();
  return "";
}

std::string resolve_session_path(const std::string& path, const std::string& exe_path) {
  std::error_code ec;
  if (path.empty() || fs::exists(path, ec)) return path;
  const fs::path p(path);
  if (p.is_absolute()) return path;
  const std::string sessions = find_sessions_dir(exe_path);
  if (sessions.empty()) return path;
  const fs::path root = fs::path(sessions).parent_path();
  if (fs::exists(root / p, ec)) return (root / p).string();
  if (fs::exists(fs::path(sessions) / p, ec)) return (fs::path(sessions) / p).string();
  return path;
}

int find_group_of(const std::vector<ModelGroup>& groups, const std::string& path, int* session_index) {
  if (path.empty()) return -1;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (std::size_t i = 0; i < groups[g].sessions.size(); ++i)
      if (same_file(groups[g].sessions[i].path, path)) {
        if (session_index != nullptr) *session_index = static_cast<int>(i);
        return static_cast<int>(g);
      }
  return -1;
}

}  // namespace mpc::gui
