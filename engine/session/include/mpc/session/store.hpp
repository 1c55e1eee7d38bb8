#pragma once
// SessionStore: a SQLite file holding sessions, their parameter revisions (each save a new
// row linked to its parent, so a tuning history can be walked and diffed) and runs (metrics
// and trace) tied to a revision. The schema is versioned and migrated; every write is a
// transaction; a corrupt or foreign file is refused with an InputError and left untouched.
//
// Schema version 1 (engine/session/src/store.cpp holds the migration steps, one per version):
//   meta(key TEXT PRIMARY KEY, value TEXT)   'application' = 'mpcstudio', 'schema_version'
//   sessions(id INTEGER PRIMARY KEY, name TEXT UNIQUE, created TEXT)
//   revisions(id INTEGER PRIMARY KEY, session_id -> sessions, parent_id NULL -> revisions,
//             created TEXT, note TEXT, yaml TEXT)
//   runs(id INTEGER PRIMARY KEY, revision_id -> revisions, created TEXT, metrics_json TEXT,
//        trace_csv TEXT)
// PRAGMA application_id = 0x4D504353 ("MPCS") and PRAGMA user_version = schema version mark the
// file; foreign keys are on; a busy database is waited for (5 s) before an error.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace mpc {

struct RevisionInfo {
  std::int64_t id = 0;
  std::string session;
  std::optional<std::int64_t> parent;
  std::string created;  ///< ISO 8601 UTC
  std::string note;
  std::string yaml;  ///< the session file text of this revision
};

struct RunInfo {
  std::int64_t id = 0;
  std::int64_t revision = 0;
  std::string created;
  std::string metrics_json;
  std::string trace_csv;
};

/// Whether opening a store may create or upgrade it (read_only: the file must exist and is
/// never written; inspecting commands use it).
enum class StoreAccess { read_write, read_only };

class SessionStore {
 public:
  static constexpr int kSchemaVersion = 1;
  /// Opens or creates (read_only: opens an existing store without writing). Throws
  /// InputError("store <path>", ...) for a corrupt file, a file that is not a MPC Studio store, or
  /// a newer schema; the file is not modified in those cases.
  explicit SessionStore(const std::string& path, StoreAccess access = StoreAccess::read_write);
  ~SessionStore();
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  /// New revision of `session` (created if new). parent defaults to the latest revision; an
  /// explicit parent must be a revision of the same session (else InputError("parent")).
  std::int64_t save_revision(const std::string& session, const std::string& yaml, const std::string& note = "",
                             std::optional<std::int64_t> parent = std::nullopt);
  std::optional<std::int64_t> latest_revision(const std::string& session) const;
  std::vector<std::string> sessions() const;                              ///< names, sorted
  std::vector<RevisionInfo> revisions(const std::string& session) const;  ///< oldest first
  /// Throws InputError if the id does not exist.
  RevisionInfo revision(std::int64_t id) const;
  /// Throws InputError("revision") if the revision does not exist.
  std::int64_t record_run(std::int64_t revision, const std::string& metrics_json, const std::string& trace_csv);
  std::vector<RunInfo> runs(std::int64_t revision) const;
  int schema_version() const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

}  // namespace mpc
