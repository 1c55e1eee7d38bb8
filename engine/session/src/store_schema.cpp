// The store's schema and its migrations (see store_schema.hpp and mpc/session/store.hpp).
//
// Schema version 1 (PRAGMA application_id = kApplicationId, PRAGMA user_version = 1):
//   meta(key TEXT PRIMARY KEY, value TEXT)    'application' = 'mpcstudio', 'schema_version' = '1'
//   sessions(id, name UNIQUE, created)
//   revisions(id, session_id -> sessions, parent_id NULL -> revisions, created, note, yaml)
//   runs(id, revision_id -> revisions, created, metrics_json, trace_csv)
// Times are ISO 8601 UTC with milliseconds, written by SQLite (strftime).
#include "store_schema.hpp"

#include <algorithm>
#include <optional>

#include "mpc/common/error.hpp"
#include "mpc/session/store.hpp"

namespace mpc::store_detail {
namespace {

constexpr int kApplicationId = 0x4D504353;  // "MPCS"
constexpr const char* kApplicationName = "mpcstudio";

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

/// The tables of the current schema: a marked store without one of them is damaged.
const char* const kTables[] = {"meta", "sessions", "revisions", "runs"};

std::string meta_value(const Db& db, const std::string& key) {
  Statement st(db, "SELECT value FROM meta WHERE key = ?1");
  st.bind(1, key);
  return st.step() ? st.text(0) : std::string();
}

void put_meta(const Db& db, const std::string& key, const std::string& value) {
  Statement st(db, "INSERT INTO meta(key, value) VALUES(?1, ?2) ON CONFLICT(key) DO UPDATE SET value = ?2");
  st.bind(1, key).bind(2, value).run();
}

bool has_table(const FileState& s, const std::string& name) {
  return std::binary_search(s.tables.begin(), s.tables.end(), name);
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void check_marked(const Db& db, const FileState& s) {
  if (!has_table(s, "meta")) throw_damaged(db, "it carries the MPC Studio id but has no meta table");
  if (!s.ours) throw_damaged(db, "it carries the MPC Studio id but its meta table does not name the application");
  if (s.meta_version != std::to_string(s.version)) {
    throw_damaged(db, "schema version " + std::to_string(s.version) + " in the header but '" + s.meta_version +
                          "' in the meta table");
  }
  if (s.version < 1) throw_damaged(db, "schema version " + std::to_string(s.version));
}

}  // namespace

FileState inspect(const Db& db) {
  // One state of the file for all the reads below, even while another process creates the store.
  std::optional<Transaction> snapshot;
  if (sqlite3_get_autocommit(db.handle)) snapshot.emplace(db, Transaction::reading);
  FileState s;
  {
    Statement st(db, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name");
    while (st.step()) s.tables.push_back(st.text(0));
  }
  const std::int64_t objects = query_int(db, "SELECT count(*) FROM sqlite_master");
  const std::int64_t app_id = query_int(db, "PRAGMA application_id");
  s.version = query_int(db, "PRAGMA user_version");
  s.empty = objects == 0 && app_id == 0 && s.version == 0;
  s.marked = app_id == kApplicationId;
  if (!s.marked || !has_table(s, "meta")) return s;
  s.ours = meta_value(db, "application") == kApplicationName;
  if (s.ours) s.meta_version = meta_value(db, "schema_version");
  return s;
}

void check_openable(const Db& db, const FileState& s) {
  if (s.empty) return;
  if (!s.marked) {
    throw_foreign(db, "a SQLite database of another application (no MPC Studio marker; " +
                          (s.tables.empty() ? std::string("no tables") : "tables: " + joined(s.tables)) + ")");
  }
  check_marked(db, s);
  if (s.version > SessionStore::kSchemaVersion) {
    throw InputError(db.where(), "the store has schema version " + std::to_string(s.version) +
                                     ", newer than this build reads (" + std::to_string(SessionStore::kSchemaVersion) +
                                     "); it was left untouched; upgrade MPC Studio or pass another file with --store");
  }
  if (s.version < SessionStore::kSchemaVersion) return;  // the migrations add what is missing
  for (const char* table : kTables)
    if (!has_table(s, table)) throw_damaged(db, std::string("its table '") + table + "' is missing");
}

void migrate(const Db& db) {
  Transaction tx(db);
  // Read again under the write lock: another process may have migrated meanwhile.
  const FileState s = inspect(db);
  check_openable(db, s);
  const int from = s.empty ? 0 : static_cast<int>(s.version);
  if (from == SessionStore::kSchemaVersion) return;  // nothing to do; the destructor rolls back
  for (int k = from; k < SessionStore::kSchemaVersion; ++k) exec(db, kMigrations[k]);
  put_meta(db, "application", kApplicationName);
  put_meta(db, "schema_version", std::to_string(SessionStore::kSchemaVersion));
  // PRAGMA values cannot be bound parameters; both are constants of this build.
  const std::string pragmas = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                              "; PRAGMA user_version = " + std::to_string(SessionStore::kSchemaVersion) + ";";
  exec(db, pragmas.c_str());
  tx.commit();
}

}  // namespace mpc::store_detail
