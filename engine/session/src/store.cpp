// SessionStore: sessions, revisions and runs in one SQLite file (see mpc/session/store.hpp).
//
// Opening checks the path first (a directory, a missing folder), then reads and refuses
// (without writing) a file that is not a database, a database that is not ours, a damaged store
// and a newer schema (store_schema.cpp). Only then are the migrations from the file's version up
// to kSchemaVersion applied, all in one transaction. A new or empty file is version 0. Every
// failing SQLite call is explained by store_errors.cpp.
#include "mpc/session/store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <utility>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "store_schema.hpp"
#include "store_sqlite.hpp"

namespace mpc {
namespace {

using store_detail::Db;
using store_detail::Statement;
using store_detail::Transaction;

constexpr const char* kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// Refuses a path no store can be at, before SQLite sees it.
void check_path(const Db& db, StoreAccess access) {
  const std::string& path = db.path;
  if (path.empty()) throw InputError(db.where(), "empty file name; pass a file name with --store");
  if (const char* kind = special_file_kind(path)) {
    const std::string example = std::string(kind) == "a directory" ? " (for example " + path + "/studio.db)" : "";
    throw InputError(db.where(),
                     std::string("is ") + kind + ", not a store file; pass a file name with --store" + example);
  }
  std::error_code ec;
  if (access == StoreAccess::read_only && !std::filesystem::exists(path, ec))
    throw InputError(db.where(), "no such store (reading never creates one); check the name, or save a run first");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder, ec)) {
    throw InputError(db.where(), "cannot open: the folder " + folder.string() +
                                     " does not exist; create it, or pass a store in another folder with --store");
  }
}

void open_connection(Db& db, StoreAccess access) {
  const int flags =
      access == StoreAccess::read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(db.path.c_str(), &db.handle, flags, nullptr);
  if (rc == SQLITE_OK) return;
  const std::string msg = db.handle ? sqlite3_errmsg(db.handle) : sqlite3_errstr(rc);
  sqlite3_close(db.handle);
  db.handle = nullptr;
  throw InputError(db.where(), "cannot open (SQLite: " + msg +
                                   "); check that the folder is writable, or pass a store in another folder with "
                                   "--store");
}

/// Settings of the connection; none writes to the file.
void configure(const Db& db) {
  sqlite3_busy_timeout(db.handle, db.busy_wait_ms);
  sqlite3_extended_result_codes(db.handle, 1);
  store_detail::exec(db, "PRAGMA foreign_keys = ON");
  // The rollback journal is SQLite's default; FULL syncs the journal and the file at every commit,
  // so a power cut cannot lose a committed run.
  store_detail::exec(db, "PRAGMA synchronous = FULL");
}

void open_store(const Db& db, StoreAccess access) {
  configure(db);
  const store_detail::FileState s = store_detail::inspect(db);
  store_detail::check_openable(db, s);
  const bool current = !s.empty && s.version == SessionStore::kSchemaVersion;
  if (access == StoreAccess::read_only) {
    if (!current)
      throw InputError(db.where(), s.empty ? std::string("is an empty file, not an MPC Studio store")
                                           : "has an older schema; open it with a command that writes (run --store) "
                                             "to upgrade it");
    return;
  }
  // SQLite opens a file it may not write read-only without a word: say so now, not at the
  // first write after a whole simulation.
  if (sqlite3_db_readonly(db.handle, "main") == 1) store_detail::throw_read_only(db, SQLITE_READONLY);
  if (::access(store_detail::folder_of(db.path).c_str(), W_OK) != 0)
    store_detail::throw_read_only(db, SQLITE_READONLY_DIRECTORY);
  if (!current) store_detail::migrate(db);
}

void check_session_name(const std::string& session) {
  if (session.empty()) throw InputError("session", "the session name must not be empty");
}

std::int64_t session_id(const Db& db, const std::string& session) {
  {
    const std::string sql =
        std::string("INSERT INTO sessions(name, created) VALUES(?1, ") + kNow + ") ON CONFLICT(name) DO NOTHING";
    Statement st(db, sql.c_str());
    st.bind(1, session).run();
  }
  Statement st(db, "SELECT id FROM sessions WHERE name = ?1");
  st.bind(1, session);
  if (!st.step()) throw InputError(db.where(), "session '" + session + "' vanished while saving");
  return st.integer(0);
}

/// `parent` checked against the session, or the session's latest revision when not given.
std::optional<std::int64_t> parent_of(const Db& db, const std::string& session, std::int64_t sid,
                                      std::optional<std::int64_t> parent) {
  if (!parent) {
    Statement st(db, "SELECT max(id) FROM revisions WHERE session_id = ?1");
    st.bind(1, sid);
    if (st.step() && !st.is_null(0)) return st.integer(0);
    return std::nullopt;
  }
  Statement st(db, "SELECT session_id FROM revisions WHERE id = ?1");
  st.bind(1, *parent);
  if (!st.step()) {
    throw InputError("parent", "revision " + std::to_string(*parent) +
                                   " does not exist; pick one of the revisions of session '" + session + "'");
  }
  if (st.integer(0) != sid) {
    throw InputError("parent", "revision " + std::to_string(*parent) + " belongs to another session, not '" + session +
                                   "'; pick one of its own revisions");
  }
  return parent;
}

/// Inserts a revision inside the caller's transaction.
std::int64_t insert_revision(const Db& db, const std::string& session, const std::string& yaml, const std::string& note,
                             std::optional<std::int64_t> parent) {
  const std::int64_t sid = session_id(db, session);
  parent = parent_of(db, session, sid, parent);
  const std::string sql =
      std::string("INSERT INTO revisions(session_id, parent_id, created, note, yaml) VALUES(?1, ?2, ") + kNow +
      ", ?3, ?4)";
  Statement st(db, sql.c_str());
  st.bind(1, sid).bind(2, parent).bind(3, note).bind(4, yaml).run();
  return sqlite3_last_insert_rowid(db.handle);
}

/// Inserts a run inside the caller's transaction; the revision is known to exist.
std::int64_t insert_run(const Db& db, std::int64_t revision, const std::string& metrics_json,
                        const std::string& trace_csv) {
  const std::string sql =
      std::string("INSERT INTO runs(revision_id, created, metrics_json, trace_csv) VALUES(?1, ") + kNow + ", ?2, ?3)";
  Statement st(db, sql.c_str());
  st.bind(1, revision).bind(2, metrics_json).bind(3, trace_csv).run();
  return sqlite3_last_insert_rowid(db.handle);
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

SessionStore::SessionStore(const std::string& path, StoreAccess access, std::chrono::milliseconds busy_wait)
    : db_(std::make_unique<Db>()) {
  db_->path = path;
  db_->busy_wait_ms = static_cast<int>(busy_wait.count());
  check_path(*db_, access);
  open_connection(*db_, access);
  try {
    open_store(*db_, access);
  } catch (...) {
    sqlite3_close(db_->handle);
    db_->handle = nullptr;
    throw;
  }
}

SessionStore::~SessionStore() {
  if (db_->handle) sqlite3_close(db_->handle);
}

SavedRun SessionStore::save_run(const std::string& session, const std::string& yaml, const std::string& note,
                                const std::string& metrics_json, const std::string& trace_csv) {
  check_session_name(session);
  Transaction tx(*db_);
  SavedRun saved;
  saved.revision = insert_revision(*db_, session, yaml, note, std::nullopt);
  saved.run = insert_run(*db_, saved.revision, metrics_json, trace_csv);
  tx.commit();
  return saved;
}

std::int64_t SessionStore::save_revision(const std::string& session, const std::string& yaml, const std::string& note,
                                         std::optional<std::int64_t> parent) {
  check_session_name(session);
  Transaction tx(*db_);
  const std::int64_t id = insert_revision(*db_, session, yaml, note, parent);
  tx.commit();
  return id;
}

std::optional<std::int64_t> SessionStore::latest_revision(const std::string& session) const {
  Statement st(*db_, "SELECT max(r.id) FROM revisions r JOIN sessions s ON s.id = r.session_id WHERE s.name = ?1");
  st.bind(1, session);
  if (st.step() && !st.is_null(0)) return st.integer(0);
  return std::nullopt;
}

std::vector<std::string> SessionStore::sessions() const {
  Statement st(*db_, "SELECT name FROM sessions ORDER BY name");
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.text(0));
  return out;
}

std::vector<RevisionInfo> SessionStore::revisions(const std::string& session) const {
  const std::string sql = std::string(kRevisionColumns) + "WHERE s.name = ?1 ORDER BY r.id";
  Statement st(*db_, sql.c_str());
  st.bind(1, session);
  std::vector<RevisionInfo> out;
  while (st.step()) out.push_back(read_revision(st));
  return out;
}

RevisionInfo SessionStore::revision(std::int64_t id) const {
  const std::string sql = std::string(kRevisionColumns) + "WHERE r.id = ?1";
  Statement st(*db_, sql.c_str());
  st.bind(1, id);
  if (!st.step()) throw InputError("revision", "revision " + std::to_string(id) + " does not exist in " + db_->path);
  return read_revision(st);
}

std::int64_t SessionStore::record_run(std::int64_t revision, const std::string& metrics_json,
                                      const std::string& trace_csv) {
  Transaction tx(*db_);
  {
    Statement st(*db_, "SELECT 1 FROM revisions WHERE id = ?1");
    st.bind(1, revision);
    if (!st.step()) {
      throw InputError("revision", "revision " + std::to_string(revision) + " does not exist in " + db_->path +
                                       "; save the session first");
    }
  }
  const std::int64_t id = insert_run(*db_, revision, metrics_json, trace_csv);
  tx.commit();
  return id;
}

std::vector<RunInfo> SessionStore::runs(std::int64_t revision) const {
  Statement st(*db_,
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
  return static_cast<int>(store_detail::query_int(*db_, "PRAGMA user_version"));
}

}  // namespace mpc
