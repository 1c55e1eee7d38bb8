// What a failed SQLite call means for the user of a store (see store_sqlite.hpp).
//
// A store another connection holds past the busy wait is a BusyError (the CLI's exit 4: the
// input is fine, trying again later works). Everything else is an InputError (exit 2): the file
// named by --store cannot be used as it is (damaged, another kind of file, read-only, in a
// folder that cannot be written, on a full disk), and the message says which and what to do.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "mpc/common/error.hpp"
#include "store_sqlite.hpp"

namespace mpc::store_detail {
namespace {

constexpr std::string_view kSqliteMagic{"SQLite format 3\0", 16};

std::string seconds_text(int ms) {
  if (ms % 1000 == 0) return std::to_string(ms / 1000) + " s";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g s", ms / 1000.0);
  return buffer;
}

std::string first_bytes(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  return bytes;
}

bool looks_like_text(std::string_view bytes) {
  if (bytes.empty()) return false;
  for (const char c : bytes) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 && c != '\n' && c != '\r' && c != '\t') return false;
  }
  return true;
}

/// The operating system's reason behind the last failure, "" when SQLite did not keep it.
std::string system_reason(sqlite3* h) {
  const int err = sqlite3_system_errno(h);
  return err != 0 ? std::string(std::strerror(err)) + "; " : std::string();
}

/// Which step an I/O error hit, from SQLite's extended result code.
std::string io_step(int extended) {
  switch (extended) {
    case SQLITE_IOERR_READ:
    case SQLITE_IOERR_SHORT_READ:
      return "reading failed; ";
    case SQLITE_IOERR_WRITE:
      return "writing failed; ";
    case SQLITE_IOERR_FSYNC:
    case SQLITE_IOERR_DIR_FSYNC:
      return "flushing to disk failed; ";
    case SQLITE_IOERR_TRUNCATE:
      return "truncating failed; ";
    default:
      return "";
  }
}

}  // namespace

std::string folder_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

void throw_read_only(const Db& db, int extended) {
  if (extended == SQLITE_READONLY_ROLLBACK) {
    throw InputError(db.where(), "an interrupted write left " + db.path +
                                     "-journal, which must be rolled back before the store can be read; "
                                     "commands that only read do not write it: run a session once with --store " +
                                     db.path + " to recover it");
  }
  if (extended == SQLITE_READONLY_DIRECTORY) {
    throw InputError(db.where(), "cannot write: the folder " + folder_of(db.path) +
                                     " is not writable (each write creates " + db.path +
                                     "-journal there); make it writable, or pass a store in another folder "
                                     "with --store");
  }
  throw InputError(db.where(),
                   "cannot write: the file is read-only (no permission to write it); make it writable "
                   "(chmod u+w " +
                       db.path + ") or pass another file with --store");
}

void throw_damaged(const Db& db, const std::string& why) {
  throw InputError(db.where(), "the store is damaged (" + why +
                                   "); it was left untouched; restore it from a backup, or pass a new file name "
                                   "with --store");
}

void throw_foreign(const Db& db, const std::string& what_it_is) {
  throw InputError(db.where(), "is not an MPC Studio store: it is " + what_it_is +
                                   "; it was left untouched; pass a new file name with --store");
}

std::string describe_foreign_file(const std::string& path) {
  const std::string head = first_bytes(path, 512);
  const auto starts = [&](std::string_view magic) { return std::string_view(head).substr(0, magic.size()) == magic; };
  if (starts("\x89PNG\r\n\x1a\n")) return "a PNG image";
  if (starts("\xff\xd8\xff")) return "a JPEG image";
  if (starts("%PDF-")) return "a PDF document";
  if (starts("PK\x03\x04")) return "a ZIP archive";
  if (starts("\x1f\x8b")) return "a gzip file";
  if (starts("\x7f"
             "ELF"))
    return "an executable (ELF)";
  if (looks_like_text(head)) return "a text file";
  return "binary data of an unknown kind";
}

void throw_failure(const Db& db) {
  sqlite3* h = db.handle;
  const int extended = sqlite3_extended_errcode(h);
  const std::string sqlite_says = sqlite3_errmsg(h);
  switch (extended & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw BusyError(db.where() + ": busy: another process holds a lock on the store (waited " +
                      seconds_text(db.busy_wait_ms) + "); try again when it is done");
    case SQLITE_CORRUPT:
      throw_damaged(db, "SQLite: " + sqlite_says);
    case SQLITE_NOTADB:
      // SQLite says "file is not a database" for a foreign file and for a store whose first page
      // was overwritten: the header's magic string tells them apart.
      if (first_bytes(db.path, kSqliteMagic.size()) == kSqliteMagic) throw_damaged(db, "SQLite: " + sqlite_says);
      throw_foreign(db, describe_foreign_file(db.path) + ", not a SQLite database");
    case SQLITE_READONLY:
      throw_read_only(db, extended);
    case SQLITE_CANTOPEN:
      throw InputError(db.where(), "cannot write: SQLite cannot create " + db.path + "-journal beside the store (" +
                                       system_reason(h) + "SQLite: " + sqlite_says + "); make the folder " +
                                       folder_of(db.path) +
                                       " writable, or pass a store in another folder with --store");
    case SQLITE_FULL:
      throw InputError(db.where(), "cannot write: the disk is full (SQLite: " + sqlite_says +
                                       "); the store was not changed; free some space and try again");
    case SQLITE_IOERR:
      throw InputError(db.where(), "I/O error (" + io_step(extended) + system_reason(h) + "SQLite: " + sqlite_says +
                                       "); the store was not changed; check the disk and try again");
    default:
      throw InputError(db.where(), "SQLite: " + sqlite_says);
  }
}

}  // namespace mpc::store_detail
