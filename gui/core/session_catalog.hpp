#pragma once
// The shipped sessions (sessions/*.yaml) the studio offers in its model and session pickers,
// grouped by the model each one runs. Scanning reads the files; grouping is pure logic.
#include <string>
#include <vector>

namespace mpc::gui {

/// One session file found on disk.
struct SessionEntry {
  std::string path;   ///< file path as found (absolute or relative to the working directory)
  std::string file;   ///< file name ("ballbot_step.yaml")
  std::string name;   ///< session name (the file stem when the file could not be read)
  std::string model;  ///< model.name of the session ("" when unreadable)
  std::string description;
  std::string error;  ///< why load_session rejected it ("" = loads)
};

/// Sessions of one model, for the picker.
struct ModelGroup {
  std::string model;                   ///< registry name; "" collects sessions of unknown models
  std::string title;                   ///< RobotModel::title (or "Other sessions")
  std::string default_file;            ///< RobotModel::default_session ("" when none)
  int default_index = -1;              ///< index into `sessions` of the default session, -1 when not shipped
  std::vector<SessionEntry> sessions;  ///< sorted by file name
};

/// Groups `entries` by model: one group per name in `model_names` (registry order, titles and
/// default session files from builtin_models(), also for models without a session), then
/// one group ("") with the sessions whose model is not in `model_names`, if any.
std::vector<ModelGroup> group_sessions(const std::vector<SessionEntry>& entries,
                                       const std::vector<std::string>& model_names);

/// Every *.yaml directly in `dir`, sorted by file name; unreadable files are listed with `error`
/// set (their model is read from the YAML's model.name when the text parses at all). A missing
/// directory gives an empty list.
std::vector<SessionEntry> scan_sessions(const std::string& dir);

/// The shipped sessions folder: `sessions/` in the working directory, else the installed one
/// beside `exe_path` (<prefix>/bin/.. → <prefix>/share/mpcstudio/sessions), else next to the
/// source tree the executable was built from (up to four levels above `exe_path`'s folder), else
/// the source tree this library was compiled in. "" when none exists.
std::string find_sessions_dir(const std::string& exe_path = "/proc/self/exe");

/// `path` itself when it exists; else, for a relative path, the same path under the folder that
/// holds the shipped `sessions/` (see find_sessions_dir). Unchanged when nothing matches.
std::string resolve_session_path(const std::string& path, const std::string& exe_path = "/proc/self/exe");

/// Index of the group holding `path` (compared by canonical path), or -1.
int find_group_of(const std::vector<ModelGroup>& groups, const std::string& path, int* session_index = nullptr);

}  // namespace mpc::gui
