#pragma once
// The store's schema: the migration steps, what a file holds (read without writing), which
// files this build refuses, and the upgrade of a new or older file (store_schema.cpp).
#include <cstdint>
#include <string>
#include <vector>

#include "store_sqlite.hpp"

namespace mpc::store_detail {

/// What is in a file, read without writing to it.
struct FileState {
  bool empty = false;               ///< no schema objects, no application id, no user version
  bool marked = false;              ///< PRAGMA application_id is MPC Studio's
  bool ours = false;                ///< marked, and the meta table names the application
  std::int64_t version = 0;         ///< PRAGMA user_version
  std::string meta_version;         ///< meta 'schema_version' ("" if missing)
  std::vector<std::string> tables;  ///< the tables in the file, sorted
};

FileState inspect(const Db& db);
/// Refuses (InputError, the file untouched) a file this build must not write or read: another
/// application's database, a damaged store, a newer schema. `s` was read by inspect().
void check_openable(const Db& db, const FileState& s);
/// Brings a new or older file to the current schema, in one transaction.
void migrate(const Db& db);

}  // namespace mpc::store_detail
