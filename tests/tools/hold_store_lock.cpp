// Holds the write lock of a SQLite file, as another process using the store would, for the
// command-line tests of a busy store (tests/cli_store.sh):
//   mpcstudio_hold_store_lock STORE MARKER SECONDS
// Takes the lock (BEGIN IMMEDIATE), creates MARKER, holds the lock for SECONDS, then exits.
#include <sqlite3.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <thread>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s STORE MARKER SECONDS\n", argv[0]);
    return 2;
  }
  sqlite3* db = nullptr;
  if (sqlite3_open(argv[1], &db) != SQLITE_OK || sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr)) {
    std::fprintf(stderr, "%s: %s\n", argv[1], sqlite3_errmsg(db));
    sqlite3_close(db);
    return 1;
  }
  std::ofstream(argv[2]) << "locked\n";
  std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(argv[3])));
  sqlite3_close(db);
  return 0;
}
