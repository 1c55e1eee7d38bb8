// Prepared statements and transactions of the store (see store_sqlite.hpp).
#include "store_sqlite.hpp"

namespace mpc::store_detail {

Statement::Statement(const Db& db, const char* sql) : db_(db) {
  if (sqlite3_prepare_v2(db.handle, sql, -1, &stmt_, nullptr) != SQLITE_OK) throw_failure(db_);
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::bind(int i, std::int64_t v) {
  check(sqlite3_bind_int64(stmt_, i, v));
  return *this;
}

Statement& Statement::bind(int i, const std::string& v) {
  check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  return *this;
}

Statement& Statement::bind(int i, const std::optional<std::int64_t>& v) {
  check(v ? sqlite3_bind_int64(stmt_, i, *v) : sqlite3_bind_null(stmt_, i));
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw_failure(db_);
}

void Statement::run() {
  while (step()) {
  }
}

bool Statement::is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

std::int64_t Statement::integer(int col) const { return sqlite3_column_int64(stmt_, col); }

std::string Statement::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col))) : std::string();
}

void Statement::check(int rc) const {
  if (rc != SQLITE_OK) throw_failure(db_);
}

void exec(const Db& db, const char* sql) {
  if (sqlite3_exec(db.handle, sql, nullptr, nullptr, nullptr) != SQLITE_OK) throw_failure(db);
}

std::int64_t query_int(const Db& db, const char* sql) {
  Statement st(db, sql);
  return st.step() ? st.integer(0) : 0;
}

Transaction::Transaction(const Db& db, Kind kind) : db_(db) {
  exec(db_, kind == writing ? "BEGIN IMMEDIATE" : "BEGIN");
}

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.handle, "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  exec(db_, "COMMIT");
  done_ = true;
}

}  // namespace mpc::store_detail
