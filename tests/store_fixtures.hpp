#pragma once
// What the store tests share: direct SQLite access to set up files and look inside them, and
// the check that a refused file is left as it was.
#include <sqlite3.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <string>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/store.hpp"

namespace mpc::test {

/// Direct SQLite access, to set up files the store must refuse and to look inside.
struct RawDb {
  sqlite3* db = nullptr;
  explicit RawDb(const std::string& path) { REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK); }
  ~RawDb() { sqlite3_close(db); }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;
  void exec(const std::string& sql) {
    char* err = nullptr;
    const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
    INFO(sql << ": " << (err ? err : ""));
    sqlite3_free(err);
    REQUIRE(rc == SQLITE_OK);
  }
  std::string text(const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) == SQLITE_OK);
    std::string out;
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0)) {
      out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    }
    sqlite3_finalize(st);
    return out;
  }
};

/// What PRAGMA integrity_check says of the file ("ok" when sound).
inline std::string integrity(const std::string& path) { return RawDb(path).text("PRAGMA integrity_check"); }

/// Revisions that have no run (save_run writes both or neither).
inline std::string revisions_without_run(const std::string& path) {
  return RawDb(path).text("SELECT count(*) FROM revisions WHERE id NOT IN (SELECT revision_id FROM runs)");
}

/// Opens `path` as a store (read_write) expecting an InputError about it; returns its message
/// after checking that the file's bytes are what they were and no journal was left.
inline std::string refusal(const std::string& path, StoreAccess access = StoreAccess::read_write) {
  namespace fs = std::filesystem;
  const bool regular = fs::is_regular_file(path);
  const std::string before = regular ? read_file(path) : std::string();
  std::string message;
  try {
    SessionStore store(path, access);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "store " + path);
    message = e.what();
  }
  if (regular) CHECK(read_file(path) == before);
  CHECK_FALSE(fs::exists(path + "-journal"));
  CHECK_FALSE(fs::exists(path + "-wal"));
  return message;
}

}  // namespace mpc::test
