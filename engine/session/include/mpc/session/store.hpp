#pragma once
// SessionStore: a SQLite file holding sessions, their parameter revisions (each save a new
// row linked to its parent, so a tuning history can be walked and diffed) and runs (metrics
// and trace) tied to a revision. The schema is versioned and migrated; every write is one
// transaction (save_run writes a revision and its run together, so no failure leaves one without
// the other); a damaged or foreign file is refused with an InputError and left untouched.
//
// Schema version 1 (engine/session/src/store.cpp holds the migration steps, one per version):
//   meta(key TEXT PRIMARY KEY, value TEXT)   'application' = 'mpcstudio', 'schema_version'
//   sessions(id INTEGER PRIMARY KEY, name TEXT UNIQUE, created TEXT)
//   revisions(id INTEGER PRIMARY KEY, session_id -> sessions, parent_id NULL -> revisions,
//             created TEXT, note TEXT, yaml TEXT)
//   runs(id INTEGER PRIMARY KEY, revision_id -> revisions, created TEXT, metrics_json TEXT,
//        trace_csv TEXT)
// PRAGMA application_id = 0x4D504353 ("MPCS") and PRAGMA user_version = schema version mark the
// file; foreign keys are on.
//
// Journal: SQLite's rollback journal (journal_mode DELETE, synchronous FULL), not WAL. A store
// is one file a user copies, mails or keeps under version control; WAL would leave -wal and -shm
// files beside it that must travel with it, and needs shared memory that network file systems
// do not give. The rollback journal (<store>-journal) exists only while a write is in progress;
// after a crash or kill -9 the next connection that writes rolls the half-done write back.
//
// Concurrency: several processes may write one store. Each write takes the lock first (BEGIN
// IMMEDIATE), so writers queue instead of deadlocking, and a locked store is waited for
// (kStoreBusyWait, 30 s) before a BusyError ("busy: another process holds a lock on the store").
//
// Failures: BusyError for a store held past the wait; InputError for everything else, naming
// the fault and the fix: damaged (a corrupt page, a truncated file, a missing table), not a
// store (another kind of file, named, or another application's database), read-only file or
// folder, a directory at the path, disk full, I/O error.
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mpc {

namespace store_detail {
struct Db;
}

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

/// How long a store another connection holds is waited for before a BusyError.
inline constexpr std::chrono::milliseconds kStoreBusyWait{30000};

/// The ids save_run wrote.
struct SavedRun {
  std::int64_t revision = 0;
  std::int64_t run = 0;
};

class SessionStore {
 public:
  static constexpr int kSchemaVersion = 1;
  /// Opens or creates (read_only: opens an existing store without writing). Throws
  /// InputError("store <path>", ...) for a damaged file, a file that is not an MPC Studio store, a
  /// newer schema, a directory at the path, or (read_write) a file or folder that cannot be
  /// written; the file is not modified in those cases. `busy_wait`: how long any call waits for a
  /// store another connection holds.
  explicit SessionStore(const std::string& path, StoreAccess access = StoreAccess::read_write,
                        std::chrono::milliseconds busy_wait = kStoreBusyWait);
  ~SessionStore();
  SessionStore(const SessionStore&) = delete;
  SessionStore& operator=(const SessionStore&) = delete;

  /// A new revision of `session` (created if new; parent: its latest revision) and the run made
  /// with it, in one transaction: both are stored or neither.
  SavedRun save_run(const std::string& session, const std::string& yaml, const std::string& note,
                    const std::string& metrics_json, const std::string& trace_csv);
  /// New revision of `session` (created if new). parent defaults to the latest revision; an
  /// explicit parent must be a revision of the same session (else InputError("parent")).
  std::int64_t save_revision(const std::string& session, const std::string& yaml, const std::string& note = "",
                             std::optional<std::int64_t> parent = std::nullopt);
  std::optional<std::int64_t> latest_revision(const std::string& session) const;
  std::vector<std::string> sessions() const;                              ///< names, sorted
  std::vector<RevisionInfo> revisions(const std::string& session) const;  ///< oldest first
  /// Throws InputError if the id does not exist.
  RevisionInfo revision(std::int64_t id) const;
  /// A run of an existing revision. Throws InputError("revision") if the revision does not exist.
  std::int64_t record_run(std::int64_t revision, const std::string& metrics_json, const std::string& trace_csv);
  std::vector<RunInfo> runs(std::int64_t revision) const;
  int schema_version() const;

 private:
  std::unique_ptr<store_detail::Db> db_;
};

}  // namespace mpc
