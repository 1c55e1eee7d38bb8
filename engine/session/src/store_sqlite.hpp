#pragma once
// The store's SQLite plumbing: a connection, prepared statements, BEGIN IMMEDIATE transactions,
// and the one place that turns a failed SQLite call into the exception a user reads
// (store_errors.cpp).
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>

namespace mpc::store_detail {

/// An open database and what an error message needs to say about it.
struct Db {
  sqlite3* handle = nullptr;
  std::string path;
  int busy_wait_ms = 0;  ///< how long a locked store is waited for (sqlite3_busy_timeout)
  std::string where() const { return "store " + path; }
};

/// Throws the exception that explains the failure `db` holds now (sqlite3_extended_errcode):
/// BusyError for a store another connection holds past the wait, InputError for everything
/// else, its message naming what is wrong with the file (damaged, foreign, read-only, folder not
/// writable, disk full, I/O error) and what to do.
[[noreturn]] void throw_failure(const Db& db);

/// What the first bytes of a file that is not a SQLite database are: "a PNG image", "a text
/// file", ...
std::string describe_foreign_file(const std::string& path);
/// InputError: the store is damaged (`why`), left untouched; restore a backup or use another file.
[[noreturn]] void throw_damaged(const Db& db, const std::string& why);
/// The folder a store file is in ("." for a bare name).
std::string folder_of(const std::string& path);
/// InputError: the store cannot be written: `extended` is SQLite's extended result code,
/// SQLITE_READONLY for the file, SQLITE_READONLY_DIRECTORY for its folder, SQLITE_READONLY_ROLLBACK
/// for a hot journal a read-only connection cannot roll back.
[[noreturn]] void throw_read_only(const Db& db, int extended);
/// InputError: the file is not an MPC Studio store but `what_it_is`, left untouched.
[[noreturn]] void throw_foreign(const Db& db, const std::string& what_it_is);

/// A prepared statement; finalized on scope exit. Every failure goes through throw_failure.
class Statement {
 public:
  Statement(const Db& db, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, const std::string& v);
  Statement& bind(int i, const std::optional<std::int64_t>& v);
  bool step();  ///< true while there is a row
  void run();   ///< steps to the end
  bool is_null(int col) const;
  std::int64_t integer(int col) const;
  std::string text(int col) const;

 private:
  void check(int rc) const;

  const Db& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

void exec(const Db& db, const char* sql);
/// The first column of the first row as an integer (0 when there is no row).
std::int64_t query_int(const Db& db, const char* sql);

/// BEGIN IMMEDIATE on construction (the write lock is taken first, so writers queue in the busy
/// wait instead of meeting in a deadlock), or for `reading` a deferred BEGIN (several reads see
/// one state of the file); ROLLBACK on destruction unless committed.
class Transaction {
 public:
  enum Kind { writing, reading };
  explicit Transaction(const Db& db, Kind kind = writing);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  const Db& db_;
  bool done_ = false;
};

}  // namespace mpc::store_detail
