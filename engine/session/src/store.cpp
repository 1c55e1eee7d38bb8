// SessionStore: sessions, revisions and runs in one SQLite file (see mpc/store.hpp).
//
// Schema version 1 (PRAGMA application_id = kApplicationId, PRAGMA user_version = 1):
//   meta(key TEXT PRIMARY KEY, value TEXT)    'application' = 'mpcstudio', 'schema_version' = '1'
//   sessions(id, name UNIQUE, created)
//   revisions(id, session_id -> sessions, parent_id NULL -> revisions, created, note, yaml)
//   runs(id, revision_id -> revisions, created, metrics_json, trace_csv)
// Times are ISO 8601 UTC with milliseconds, written by SQLite (strftime).
//
// Opening reads first and refuses (without writing) a file that is not a database, a database
// that is not ours, and a newer schema. Only then are the migrations from the file's version
// up to kSchemaVersion applied, all in one transaction. A new or empty file is version 0.
#include "mpc/session/store.hpp"

#include <sqlite3.h>

#include <filesystem>
#include <utility>

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

constexpr int kApplicationId = 0x4D504353;  // "MPCS"
constexpr const char* kApplicationName = "mpcstudio";
constexpr int kBusyTimeoutMs = 5000;
constexpr const char* kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// Migration k -> k + 1 is kMigrations[k]. Append a step to move the schema forward; never
/// edit a released one.
const char* const kMigrations[] = {
    // 0 -> 1: the first schema.
    R"sql(
    CREATE TABLE meta(
      key   TEXT PRIMARY KEY,
      value TEXT NOT NULL
    );
    CREATE TABLE sessions(
      id      INTEGER PRIMARY KEY,
      name    TEXT NOT NULL UNIQUE,
      created TEXT NOT NULL
    );
    CREATE TABLE revisions(
      id         INTEGER PRIMARY KEY,
      session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
      parent_id  INTEGER NULL REFERENCES revisions(id),
      created    TEXT NOT NULL,
      note       TEXT NOT NULL DEFAULT '',
      yaml       TEXT NOT NULL
    );
    CREATE INDEX revisions_by_session ON revisions(session_id, id);
    CREATE TABLE runs(
      id           INTEGER PRIMARY KEY,
      revision_id  INTEGER NOT NULL REFERENCES revisions(id) ON DELETE CASCADE,
      created      TEXT NOT NULL,
      metrics_json TEXT NOT NULL,
      trace_csv    TEXT NOT NULL
    );
    CREATE INDEX runs_by_revision ON runs(revision_id, id);
    )sql",
};
constexpr int kMigrationCount = static_cast<int>(sizeof kMigrations / sizeof kMigrations[0]);
static_assert(kMigrationCount == SessionStore::kSchemaVersion, "one migration step per schema version");

/// An InputError that keeps SQLite's primary result code, so callers can tell "not a
/// database" from "busy".
class SqliteError : public InputError {
 public:
  SqliteError(const std::string& where, sqlite3* db)
      : InputError(where, std::string("SQLite: ") + sqlite3_errmsg(db)), code_(sqlite3_errcode(db) & 0xff) {}
  int code() const { return code_; }

 private:
  int code_;
};

/// A prepared statement; finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& where, const char* sql) : db_(db), where_(where) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail();
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  Statement& bind(int i, const std::string& v) {
    check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind(int i, const std::optional<std::int64_t>& v) {
    check(v ? sqlite3_bind_int64(stmt_, i, *v) : sqlite3_bind_null(stmt_, i));
    return *this;
  }
  /// True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail();
  }
  void run() {
    while (step()) {
    }
  }
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  std::int64_t integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::string text(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col))) : std::string();
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail();
  }
  [[noreturn]] void fail() { throw SqliteError(where_, db_); }

  sqlite3* db_;
  std::string where_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(sqlite3* db, const std::string& where, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    sqlite3_free(err);
    throw SqliteError(where, db);
  }
}

/// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless committed.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& where) : db_(db), where_(where) { exec(db_, where_, "BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    exec(db_, where_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  std::string where_;
  bool done_ = false;
};

std::int64_t pragma_int(sqlite3* db, const std::string& where, const char* sql) {
  Statement st(db, where, sql);
  return st.step() ? st.integer(0) : 0;
}

/// What is in a file, read without writing to it.
struct FileState {
  bool empty = false;        ///< no schema objects, no application id, no user version
  bool ours = false;         ///< application id and meta marker match
  std::int64_t version = 0;  ///< PRAGMA user_version
  std::string meta_version;  ///< meta 'schema_version' ("" if missing)
};

FileState inspect(sqlite3* db, const std::string& where) {
  FileState s;
  const std::int64_t objects = pragma_int(db, where, "SELECT count(*) FROM sqlite_master");
  const std::int64_t app_id = pragma_int(db, where, "PRAGMA application_id");
  s.version = pragma_int(db, where, "PRAGMA user_version");
  s.empty = objects == 0 && app_id == 0 && s.version == 0;
  if (s.empty || app_id != kApplicationId) return s;
  if (pragma_int(db, where, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'") == 0) {
    return s;
  }
  Statement marker(db, where, "SELECT value FROM meta WHERE key = ?1");
  marker.bind(1, std::string("application"));
  s.ours = marker.step() && marker.text(0) == kApplicationName;
  if (!s.ours) return s;
  Statement version(db, where, "SELECT value FROM meta WHERE key = ?1");
  version.bind(1, std::string("schema_version"));
  if (version.step()) s.meta_version = version.text(0);
  return s;
}

/// Refuses files this build must not touch. `s` was read by inspect().
void check_openable(const FileState& s, const std::string& where) {
  if (s.empty) return;
  if (!s.ours) {
    throw InputError(where,
                     "is not an MPC Studio store (a SQLite database without the MPC Studio marker); it was left "
                     "untouched; pass a new file name with --store");
  }
  if (s.meta_version != std::to_string(s.version)) {
    throw InputError(where, "the store is damaged: schema version " + std::to_string(s.version) +
                                " in the header but '" + s.meta_version +
                                "' in the meta table; it was left untouched; pass a new file name with --store");
  }
  if (s.version > SessionStore::kSchemaVersion) {
    throw InputError(where, "the store has schema version " + std::to_string(s.version) +
                                ", newer than this build reads (" + std::to_string(SessionStore::kSchemaVersion) +
                                "); it was left untouched; upgrade MPC Studio or pass another file with --store");
  }
  if (s.version < 1) {
    throw InputError(where, "the store is damaged: schema version " + std::to_string(s.version) +
                                "; it was left untouched; pass a new file name with --store");
  }
}

/// Applies kMigrations[from .. kSchemaVersion - 1] and stamps the version, in one transaction.
void migrate(sqlite3* db, const std::string& where) {
  Transaction tx(db, where);
  // Read again under the write lock: another process may have migrated meanwhile.
  const FileState s = inspect(db, where);
  check_openable(s, where);
  const int from = s.empty ? 0 : static_cast<int>(s.version);
  if (from == SessionStore::kSchemaVersion) return;  // nothing to do; the destructor rolls back
  for (int k = from; k < SessionStore::kSchemaVersion; ++k) exec(db, where, kMigrations[k]);

  Statement put(db, where, "INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO UPDATE SET value = ?2");
  put.bind(1, std::string("application")).bind(2, std::string(kApplicationName)).run();
  Statement put_version(db, where,
                        "INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO UPDATE SET value = ?2");
  put_version.bind(1, std::string("schema_version")).bind(2, std::to_string(SessionStore::kSchemaVersion)).run();
  // PRAGMA values cannot be bound parameters; both are constants of this build.
  const std::string pragmas = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                              "; PRAGMA user_version = " + std::to_string(SessionStore::kSchemaVersion) + ";";
  exec(db, where, pragmas.c_str());
  tx.commit();
}

RevisionInfo read_revision(const Statement& st) {
  RevisionInfo r;
  r.id = st.integer(0);
  r.session = st.text(1);
  if (!st.is_null(2)) r.parent = st.integer(2);
  r.created = st.text(3);
  r.note = st.text(4);
  r.yaml = st.text(5);
  return r;
}

constexpr const char* kRevisionColumns =
    "SELECT r.id, s.name, r.parent_id, r.created, r.note, r.yaml FROM revisions r JOIN sessions s ON s.id = "
    "r.session_id ";

}  // namespace

SessionStore::SessionStore(const std::string& path, StoreAccess access) : path_(path) {
  const std::string where = "store " + path;
  if (path.empty()) throw InputError(where, "empty file name; pass a file name with --store");
  const bool read_only = access == StoreAccess::read_only;
  std::error_code ec;
  if (read_only && !std::filesystem::exists(path, ec))
    throw InputError(where, "no such store (reading never creates one); check the name, or save a run first");
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(where, "cannot open: " + msg + "; check that the folder exists and is writable");
  }
  try {
    sqlite3_busy_timeout(db_, kBusyTimeoutMs);
    sqlite3_extended_result_codes(db_, 1);
    exec(db_, where, "PRAGMA foreign_keys = ON");
    FileState s;
    try {
      s = inspect(db_, where);
    } catch (const SqliteError& e) {
      const std::string reason = sqlite3_errstr(e.code());
      if (e.code() == SQLITE_NOTADB || e.code() == SQLITE_CORRUPT) {
        // Not a database, or a damaged one: SQLite says which ("file is not a database").
        throw InputError(where, "is not an MPC Studio store (" + reason +
                                    "); it was left untouched; pass a new file name with --store");
      }
      throw InputError(where, "cannot read: " + reason);
    }
    check_openable(s, where);
    if (read_only && (s.empty || s.version < kSchemaVersion))
      throw InputError(where, s.empty ? std::string("is an empty file, not an MPC Studio store")
                                      : "has an older schema; open it with a command that writes (run --store) "
                                        "to upgrade it");
    if (!read_only && (s.empty || s.version < kSchemaVersion)) migrate(db_, where);
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

SessionStore::~SessionStore() {
  if (db_) sqlite3_close(db_);
}

std::int64_t SessionStore::save_revision(const std::string& session, const std::string& yaml, const std::string& note,
                                         std::optional<std::int64_t> parent) {
  const std::string where = "store " + path_;
  if (session.empty()) throw InputError("session", "the session name must not be empty");
  Transaction tx(db_, where);
  {
    const std::string sql =
        std::string("INSERT INTO sessions(name, created) VALUES(?1, ") + kNow + ") ON CONFLICT(name) DO NOTHING";
    Statement st(db_, where, sql.c_str());
    st.bind(1, session).run();
  }
  std::int64_t session_id = 0;
  {
    Statement st(db_, where, "SELECT id FROM sessions WHERE name = ?1");
    st.bind(1, session);
    if (!st.step()) throw InputError(where, "session '" + session + "' vanished while saving");
    session_id = st.integer(0);
  }
  if (parent) {
    Statement st(db_, where, "SELECT session_id FROM revisions WHERE id = ?1");
    st.bind(1, *parent);
    if (!st.step()) {
      throw InputError("parent", "revision " + std::to_string(*parent) +
                                     " does not exist; pick one of the revisions "
                                     "of session '" +
                                     session + "'");
    }
    if (st.integer(0) != session_id) {
      throw InputError("parent", "revision " + std::to_string(*parent) + " belongs to another session, not '" +
                                     session + "'; pick one of its own revisions");
    }
  } else {
    Statement st(db_, where, "SELECT max(id) FROM revisions WHERE session_id = ?1");
    st.bind(1, session_id);
    if (st.step() && !st.is_null(0)) parent = st.integer(0);
  }
  std::int64_t id = 0;
  {
    const std::string sql = std::string(
                                "INSERT INTO revisions(session_id, parent_id, created, note, yaml) VALUES(?1, "
                                "?2, ") +
                            kNow + ", ?3, ?4)";
    Statement st(db_, where, sql.c_str());
    st.bind(1, session_id).bind(2, parent).bind(3, note).bind(4, yaml).run();
    id = sqlite3_last_insert_rowid(db_);
  }
  tx.commit();
  return id;
}

std::optional<std::int64_t> SessionStore::latest_revision(const std::string& session) const {
  Statement st(db_, "store " + path_,
               "SELECT max(r.id) FROM revisions r JOIN sessions s ON s.id = r.session_id WHERE s.name = ?1");
  st.bind(1, session);
  if (st.step() && !st.is_null(0)) return st.integer(0);
  return std::nullopt;
}

std::vector<std::string> SessionStore::sessions() const {
  Statement st(db_, "store " + path_, "SELECT name FROM sessions ORDER BY name");
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.text(0));
  return out;
}

std::vector<RevisionInfo> SessionStore::revisions(const std::string& session) const {
  const std::string sql = std::string(kRevisionColumns) + "WHERE s.name = ?1 ORDER BY r.id";
  Statement st(db_, "store " + path_, sql.c_str());
  st.bind(1, session);
  std::vector<RevisionInfo> out;
  while (st.step()) out.push_back(read_revision(st));
  return out;
}

RevisionInfo SessionStore::revision(std::int64_t id) const {
  const std::string sql = std::string(kRevisionColumns) + "WHERE r.id = ?1";
  Statement st(db_, "store " + path_, sql.c_str());
  st.bind(1, id);
  if (!st.step()) throw InputError("revision", "revision " + std::to_string(id) + " does not exist in " + path_);
  return read_revision(st);
}

std::int64_t SessionStore::record_run(std::int64_t revision, const std::string& metrics_json,
                                      const std::string& trace_csv) {
  const std::string where = "store " + path_;
  Transaction tx(db_, where);
  {
    Statement st(db_, where, "SELECT 1 FROM revisions WHERE id = ?1");
    st.bind(1, revision);
    if (!st.step()) {
      throw InputError("revision", "revision " + std::to_string(revision) + " does not exist in " + path_ +
                                       "; save the session first");
    }
  }
  std::int64_t id = 0;
  {
    const std::string sql =
        std::string("INSERT INTO runs(revision_id, created, metrics_json, trace_csv) VALUES(?1, ") + kNow + ", ?2, ?3)";
    Statement st(db_, where, sql.c_str());
    st.bind(1, revision).bind(2, metrics_json).bind(3, trace_csv).run();
    id = sqlite3_last_insert_rowid(db_);
  }
  tx.commit();
  return id;
}

std::vector<RunInfo> SessionStore::runs(std::int64_t revision) const {
  Statement st(db_, "store " + path_,
               "SELECT id, revision_id, created, metrics_json, trace_csv FROM runs WHERE revision_id = ?1 ORDER BY id");
  st.bind(1, revision);
  std::vector<RunInfo> out;
  while (st.step()) {
    RunInfo r;
    r.id = st.integer(0);
    r.revision = st.integer(1);
    r.created = st.text(2);
    r.metrics_json = st.text(3);
    r.trace_csv = st.text(4);
    out.push_back(std::move(r));
  }
  return out;
}

int SessionStore::schema_version() const {
  return static_cast<int>(pragma_int(db_, "store " + path_, "PRAGMA user_version"));
}

}  // namespace mpc
