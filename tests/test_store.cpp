// The SQLite session store ([store]) and the atomic file helpers ([io]).
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <filesystem>
#include <random>
#include <regex>
#include <thread>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/store.hpp"
#include "store_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;
using mpc::test::RawDb;
using mpc::test::refusal;

namespace {

namespace fs = std::filesystem;

/// A fresh folder under the system temp directory, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path =
        fs::temp_directory_path() / ("mpcstudio-store-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

const std::string kYaml1 = "version: 1\nname: a\n";
const std::string kYaml2 = "version: 1\nname: b\n";
const std::string kYaml3 = "version: 1\nname: c\n";

}  // namespace

// [SECTION] SessionStore

TEST_CASE("a new store file gets the schema, the marker and the version", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  {
    SessionStore store(path);
    CHECK(store.schema_version() == SessionStore::kSchemaVersion);
    CHECK(store.sessions().empty());
    CHECK_FALSE(store.latest_revision("nothing").has_value());
  }
  RawDb raw(path);
  CHECK(raw.text("SELECT value FROM meta WHERE key = 'application'") == "mpcstudio");
  CHECK(raw.text("SELECT value FROM meta WHERE key = 'schema_version'") == "1");
  CHECK(raw.text("PRAGMA user_version") == "1");
  CHECK(raw.text("PRAGMA application_id") == std::to_string(0x4D504353));
  CHECK(raw.text("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name IN "
                 "('meta', 'sessions', 'revisions', 'runs')") == "4");

  // An existing empty file counts as new.
  const std::string empty = dir.file("empty.db");
  write_file_atomic(empty, "");
  SessionStore store(empty);
  CHECK(store.schema_version() == 1);
}

TEST_CASE("revisions form a parent chain; latest, order and lookup", "[store]") {
  TempDir dir;
  SessionStore store(dir.file("studio.db"));
  const auto r1 = store.save_revision("tumbller", kYaml1, "first");
  const auto r2 = store.save_revision("tumbller", kYaml2, "more Q");
  const auto r3 = store.save_revision("tumbller", kYaml3);
  const auto branch = store.save_revision("tumbller", kYaml2, "branch from the first", r1);
  const auto other = store.save_revision("ballbot", kYaml1);

  CHECK(store.latest_revision("tumbller") == branch);
  CHECK(store.latest_revision("ballbot") == other);
  CHECK(store.sessions() == std::vector<std::string>{"ballbot", "tumbller"});

  const auto revs = store.revisions("tumbller");
  REQUIRE(revs.size() == 4);
  CHECK(revs[0].id == r1);
  CHECK_FALSE(revs[0].parent.has_value());
  CHECK(revs[1].id == r2);
  CHECK(revs[1].parent == r1);  // parent defaults to the latest revision
  CHECK(revs[2].id == r3);
  CHECK(revs[2].parent == r2);
  CHECK(revs[3].id == branch);
  CHECK(revs[3].parent == r1);
  CHECK(revs[0].note == "first");
  CHECK(revs[2].note.empty());
  CHECK(revs[1].yaml == kYaml2);
  CHECK(revs[1].session == "tumbller");
  const std::regex iso(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3}Z)");
  CHECK(std::regex_match(revs[0].created, iso));

  const RevisionInfo one = store.revision(r3);
  CHECK(one.yaml == kYaml3);
  CHECK(one.parent == r2);
  CHECK(one.session == "tumbller");
  CHECK_THROWS_AS(store.revision(99999), InputError);
  CHECK(store.revisions("unknown").empty());

  // A parent must exist and belong to the same session.
  CHECK_THROWS_WITH(store.save_revision("tumbller", kYaml1, "", 99999), Contains("does not exist"));
  CHECK_THROWS_WITH(store.save_revision("tumbller", kYaml1, "", other), Contains("belongs to another session"));
  CHECK_THROWS_AS(store.save_revision("", kYaml1), InputError);
  CHECK(store.revisions("tumbller").size() == 4);
}

TEST_CASE("runs are recorded against a revision", "[store]") {
  TempDir dir;
  SessionStore store(dir.file("studio.db"));
  const auto r1 = store.save_revision("s", kYaml1);
  const auto r2 = store.save_revision("s", kYaml2);
  const auto a = store.record_run(r2, R"({"rmse": {"x": 0.01}})", "t,x\n0,0\n");
  const auto b = store.record_run(r2, R"({"rmse": {"x": 0.02}})", "t,x\n0,1\n");
  const auto runs = store.runs(r2);
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].id == a);
  CHECK(runs[1].id == b);
  CHECK(runs[0].revision == r2);
  CHECK(runs[1].metrics_json == R"({"rmse": {"x": 0.02}})");
  CHECK(runs[0].trace_csv == "t,x\n0,0\n");
  CHECK_FALSE(runs[0].created.empty());
  CHECK(store.runs(r1).empty());
  CHECK_THROWS_WITH(store.record_run(12345, "{}", ""), Contains("revision 12345 does not exist"));
}

TEST_CASE("save_run stores a revision and its run together, or neither", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  SessionStore store(path);
  const SavedRun a = store.save_run("s", kYaml1, "first", R"({"rmse": {"x": 0.1}})", "t,x\n0,0\n");
  const SavedRun b = store.save_run("s", kYaml2, "", "{}", "t,x\n0,1\n");
  const auto revs = store.revisions("s");
  REQUIRE(revs.size() == 2);
  CHECK(revs[0].id == a.revision);
  CHECK(revs[0].note == "first");
  CHECK(revs[1].id == b.revision);
  CHECK(revs[1].parent == a.revision);
  REQUIRE(store.runs(a.revision).size() == 1);
  CHECK(store.runs(a.revision)[0].id == a.run);
  CHECK(store.runs(a.revision)[0].metrics_json == R"({"rmse": {"x": 0.1}})");
  CHECK(store.runs(b.revision)[0].trace_csv == "t,x\n0,1\n");

  // The run's insert fails: the revision (and a session new with it) goes too.
  {
    RawDb raw(path);
    raw.exec(
        "CREATE TRIGGER refuse_run BEFORE INSERT ON runs WHEN NEW.metrics_json = 'fail' "
        "BEGIN SELECT RAISE(ABORT, 'refused by test'); END");
  }
  CHECK_THROWS_WITH(store.save_run("s", kYaml3, "", "fail", ""), "store " + path + ": SQLite: refused by test");
  CHECK_THROWS_AS(store.save_run("new", kYaml3, "", "fail", ""), InputError);
  CHECK(store.revisions("s").size() == 2);
  CHECK(store.sessions() == std::vector<std::string>{"s"});

  // The runs table dropped by another program while the store is open: no revision is left
  // without its run.
  {
    RawDb raw(path);
    raw.exec("DROP TABLE runs");
  }
  CHECK_THROWS_WITH(store.save_run("s", kYaml3, "", "{}", ""), Contains("no such table: runs"));
  CHECK(RawDb(path).text("SELECT count(*) FROM revisions") == "2");
  CHECK_THROWS_AS(store.save_run("", kYaml1, "", "{}", ""), InputError);
}

TEST_CASE("the store is one file: a rollback journal, no WAL files beside it", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  {
    SessionStore store(path);
    for (int i = 0; i < 5; ++i) store.save_run("s", kYaml1, "", "{}", std::string(10000, 'x'));
    CHECK(dir.listing() == std::vector<std::string>{"studio.db"});
  }
  CHECK(RawDb(path).text("PRAGMA journal_mode") == "delete");
  CHECK(dir.listing() == std::vector<std::string>{"studio.db"});
}

TEST_CASE("a store reopened from its file reads back everything", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  std::int64_t r1 = 0, r2 = 0, run = 0;
  const std::string tricky = "it's; DROP TABLE sessions; --\n\"quoted\" ünïcode";
  const std::string big(200000, 'x');
  {
    SessionStore store(path);
    r1 = store.save_revision(tricky, kYaml1, tricky);
    r2 = store.save_revision(tricky, big);
    run = store.record_run(r2, "{}", big);
  }
  SessionStore store(path);
  CHECK(store.schema_version() == 1);
  CHECK(store.sessions() == std::vector<std::string>{tricky});
  CHECK(store.latest_revision(tricky) == r2);
  const auto revs = store.revisions(tricky);
  REQUIRE(revs.size() == 2);
  CHECK(revs[0].id == r1);
  CHECK(revs[0].note == tricky);
  CHECK(revs[1].yaml == big);
  CHECK(revs[1].parent == r1);
  REQUIRE(store.runs(r2).size() == 1);
  CHECK(store.runs(r2)[0].id == run);
  CHECK(store.runs(r2)[0].trace_csv == big);
  // Still writable after reopening.
  CHECK(store.save_revision(tricky, kYaml3) > r2);
}

TEST_CASE("a file that is not a database is refused, named, and left untouched", "[store]") {
  TempDir dir;
  const std::string notes = dir.file("notes.db");
  std::string text;
  for (int i = 0; i < 200; ++i) text += "this is a text file, not a database; line " + std::to_string(i) + "\n";
  write_file_atomic(notes, text);
  CHECK(refusal(notes) == "store " + notes +
                              ": is not an MPC Studio store: it is a text file, not a SQLite database; it was left "
                              "untouched; pass a new file name with --store");

  const std::string png = dir.file("plot.png");
  write_file_atomic(png, std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16) + std::string(2000, '\x11'));
  CHECK(refusal(png) == "store " + png +
                            ": is not an MPC Studio store: it is a PNG image, not a SQLite database; it was left "
                            "untouched; pass a new file name with --store");
  const std::string binary = dir.file("blob.db");
  write_file_atomic(binary, std::string(3000, '\x01'));
  CHECK_THAT(refusal(binary), Contains("it is binary data of an unknown kind, not a SQLite database"));
}

TEST_CASE("a store whose pages were overwritten is called damaged, never repaired in place", "[store]") {
  TempDir dir;
  const std::string damaged = dir.file("damaged.db");
  {
    SessionStore store(damaged);
    store.save_revision("s", kYaml1);
  }
  std::string bytes = read_file(damaged);
  REQUIRE(bytes.size() > 4096);
  for (std::size_t i = 16; i < bytes.size(); ++i) bytes[i] = static_cast<char>(0xA5 ^ (i * 131));
  write_file_atomic(damaged, bytes);
  CHECK(refusal(damaged) == "store " + damaged +
                                ": the store is damaged (SQLite: file is not a database); it was left untouched; "
                                "restore it from a backup, or pass a new file name with --store");
}

TEST_CASE("a SQLite database of another application is refused and left untouched", "[store]") {
  TempDir dir;
  const std::string path = dir.file("other.db");
  {
    RawDb raw(path);
    raw.exec("CREATE TABLE customers(id INTEGER PRIMARY KEY, name TEXT); INSERT INTO customers(name) VALUES('a')");
  }
  CHECK(refusal(path) == "store " + path +
                             ": is not an MPC Studio store: it is a SQLite database of another application (no "
                             "MPC Studio marker; tables: customers); it was left untouched; pass a new file name "
                             "with --store");

  // A database with our table names but without the marker is not ours either.
  const std::string lookalike = dir.file("lookalike.db");
  {
    RawDb raw(lookalike);
    raw.exec("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT); INSERT INTO meta VALUES('application', 'other')");
  }
  CHECK_THAT(refusal(lookalike), Contains("another application (no MPC Studio marker; tables: meta)"));

  // An empty database of another application (its id set, no tables) is not taken over.
  const std::string stamped = dir.file("stamped.db");
  {
    RawDb raw(stamped);
    raw.exec("PRAGMA application_id = 1234");
  }
  CHECK_THAT(refusal(stamped), Contains("another application (no MPC Studio marker; no tables)"));
}

TEST_CASE("a store with our marker but a missing table or meta row is damaged", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  { SessionStore store(path); }
  RawDb(path).exec("DROP TABLE runs");
  CHECK(refusal(path) == "store " + path +
                             ": the store is damaged (its table 'runs' is missing); it was left untouched; restore it "
                             "from a backup, or pass a new file name with --store");
  RawDb(path).exec("DELETE FROM meta WHERE key = 'application'");
  CHECK_THAT(refusal(path),
             Contains("damaged (it carries the MPC Studio id but its meta table does not name the application)"));
}

TEST_CASE("a store with a newer schema is refused and left untouched", "[store]") {
  TempDir dir;
  const std::string path = dir.file("future.db");
  {
    SessionStore store(path);
    store.save_revision("s", kYaml1);
  }
  RawDb(path).exec("UPDATE meta SET value = '2' WHERE key = 'schema_version'; PRAGMA user_version = 2;");
  CHECK(refusal(path) == "store " + path +
                             ": the store has schema version 2, newer than this build reads (1); it was left "
                             "untouched; upgrade MPC Studio or pass another file with --store");

  // Header and meta table disagreeing is damage, not a version to guess at.
  const std::string odd = dir.file("odd.db");
  { SessionStore store(odd); }
  RawDb(odd).exec("UPDATE meta SET value = '7' WHERE key = 'schema_version'");
  CHECK(refusal(odd) == "store " + odd +
                            ": the store is damaged (schema version 1 in the header but '7' in the meta table); it "
                            "was left untouched; restore it from a backup, or pass a new file name with --store");
}

TEST_CASE("a failing write rolls back and leaves the store consistent", "[store]") {
  TempDir dir;
  const std::string path = dir.file("studio.db");
  SessionStore store(path);
  const auto r1 = store.save_revision("a", kYaml1);

  // Fails after the new session row was inserted: that row must go too.
  CHECK_THROWS_AS(store.save_revision("b", kYaml2, "", r1), InputError);
  CHECK(store.sessions() == std::vector<std::string>{"a"});

  // A failure inside SQLite itself (a trigger aborting the revision insert).
  {
    RawDb raw(path);
    raw.exec(
        "CREATE TRIGGER refuse BEFORE INSERT ON revisions WHEN NEW.note = 'fail' "
        "BEGIN SELECT RAISE(ABORT, 'refused by test'); END");
  }
  CHECK_THROWS_WITH(store.save_revision("c", kYaml3, "fail"), Contains("refused by test"));
  CHECK(store.sessions() == std::vector<std::string>{"a"});
  CHECK(store.revisions("a").size() == 1);
  {
    RawDb raw(path);
    raw.exec(
        "CREATE TRIGGER refuse_run BEFORE INSERT ON runs WHEN NEW.metrics_json = 'fail' "
        "BEGIN SELECT RAISE(ABORT, 'refused by test'); END");
  }
  CHECK_THROWS_AS(store.record_run(r1, "fail", ""), InputError);
  CHECK(store.runs(r1).empty());

  // The connection is not left inside a transaction: later writes work and persist.
  const auto r2 = store.save_revision("a", kYaml2);
  CHECK(store.revisions("a").back().id == r2);
  CHECK(store.revisions("a").back().parent == r1);
  CHECK(store.record_run(r2, "{}", "") > 0);
  RawDb raw(path);
  CHECK(raw.text("SELECT count(*) FROM revisions") == "2");
  CHECK(raw.text("PRAGMA foreign_key_check") == "");
}

TEST_CASE("a store in a folder that does not exist is refused", "[store]") {
  TempDir dir;
  const std::string path = dir.file("missing/studio.db");
  try {
    SessionStore store(path);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == "store " + path);
    CHECK(e.what() == "store " + path + ": cannot open: the folder " + dir.file("missing") +
                          " does not exist; create it, or pass a store in another folder with --store");
  }
  CHECK_FALSE(fs::exists(dir.path / "missing"));
}

// [SECTION] Atomic files

TEST_CASE("write_file_atomic writes, replaces and leaves no temporary files", "[io]") {
  TempDir dir;
  const std::string path = dir.file("a.txt");
  write_file_atomic(path, "first");
  CHECK(read_file(path) == "first");
  write_file_atomic(path, std::string("second\0with nul", 15));
  CHECK(read_file(path) == std::string("second\0with nul", 15));
  write_file_atomic(path, "");
  CHECK(read_file(path).empty());
  CHECK(dir.listing() == std::vector<std::string>{"a.txt"});

  // Replacing keeps the file's permissions.
  REQUIRE(::chmod(path.c_str(), 0640) == 0);
  write_file_atomic(path, "third");
  struct stat st {};
  REQUIRE(::stat(path.c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0640);
}

TEST_CASE("write_file_atomic follows symbolic links and refuses what is not a regular file", "[io]") {
  TempDir dir;
  const std::string real = dir.file("real.json"), link = dir.file("link.json");
  write_file_atomic(real, "old");
  fs::create_symlink("real.json", link);  // relative, resolved against the link's folder
  write_file_atomic(link, "new");
  CHECK(fs::is_symlink(link));  // the link is kept, the file it names replaced
  CHECK(read_file(real) == "new");
  fs::create_symlink("dangling_target.json", dir.file("dangling.json"));
  write_file_atomic(dir.file("dangling.json"), "made");
  CHECK(read_file(dir.file("dangling_target.json")) == "made");

  const std::string fifo = dir.file("pipe");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THROWS_WITH(write_file_atomic(fifo, "x"), Contains("FIFO") && Contains("regular file"));
  struct stat st {};
  REQUIRE(::lstat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));  // still the FIFO, not replaced by a file
  CHECK_THROWS_WITH(write_file_atomic("/dev/null", "x"), Contains("a device"));
  // Reading: a FIFO with no writer and /dev/zero are refused at once instead of waiting or
  // reading until memory runs out.
  CHECK_THROWS_WITH(read_file(fifo), Contains("FIFO") && Contains("regular file"));
  CHECK_THROWS_WITH(read_file("/dev/zero"), Contains("a device"));
}

TEST_CASE("write_file_atomic into a missing folder throws and creates nothing", "[io]") {
  TempDir dir;
  const std::string path = dir.file("no/such/folder/a.txt");
  try {
    write_file_atomic(path, "x");
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == path);
    CHECK_THAT(e.what(), Contains("No such file or directory"));
  }
  CHECK_FALSE(fs::exists(dir.path / "no"));
  CHECK(dir.listing().empty());

  // A directory in the way is not replaced.
  fs::create_directory(dir.path / "d");
  CHECK_THROWS_AS(write_file_atomic(dir.file("d"), "x"), InputError);
  CHECK(fs::is_directory(dir.path / "d"));
}

TEST_CASE("a write that fails half-way keeps the old file and removes the temporary", "[io]") {
  TempDir dir;
  const std::string path = dir.file("a.txt");
  write_file_atomic(path, "old content");

  // Limit the file size so write() fails with EFBIG part-way through the new content.
  std::string error;
  try {
    const mpc::test::FileSizeLimit limit(4096);
    write_file_atomic(path, std::string(100000, 'n'));
  } catch (const InputError& e) {
    error = e.what();
  }

  CHECK_THAT(error, Contains(path));
  CHECK_THAT(error, Contains("File too large"));
  CHECK(read_file(path) == "old content");
  CHECK(dir.listing() == std::vector<std::string>{"a.txt"});
}

TEST_CASE("a reader sees the old or the new content, never a mix", "[io]") {
  TempDir dir;
  const std::string path = dir.file("a.txt");
  const std::string a(300000, 'a');
  const std::string b(200000, 'b');
  write_file_atomic(path, a);
  std::atomic<bool> done{false};
  std::atomic<int> bad{0}, reads{0};
  std::thread reader([&] {
    while (!done) {
      const std::string got = read_file(path);
      if (got != a && got != b) ++bad;
      ++reads;
    }
  });
  for (int i = 0; i < 40; ++i) write_file_atomic(path, i % 2 ? a : b);
  done = true;
  reader.join();
  CHECK(bad == 0);
  CHECK(reads > 0);
  CHECK(dir.listing() == std::vector<std::string>{"a.txt"});
}

TEST_CASE("read_file names the path and the reason", "[io]") {
  TempDir dir;
  const std::string missing = dir.file("missing.txt");
  try {
    read_file(missing);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.where() == missing);
    CHECK_THAT(e.what(), Contains("cannot open: No such file or directory"));
  }
  CHECK_THROWS_WITH(read_file(dir.path.string()), Contains("cannot open: it is a directory"));
}

TEST_CASE("opening a store read-only never creates or changes a file", "[store]") {
  TempDir dir;
  const std::string path = dir.file("typo.db");
  CHECK_THROWS_WITH(SessionStore(path, StoreAccess::read_only), Contains("no such store"));
  CHECK_FALSE(fs::exists(path));
  {
    SessionStore writer(path);
    writer.save_revision("s", "version: 1\n", "first");
  }
  const auto before = fs::last_write_time(path);
  const auto size = fs::file_size(path);
  {
    SessionStore reader(path, StoreAccess::read_only);
    CHECK(reader.sessions() == std::vector<std::string>{"s"});
  }
  CHECK(fs::file_size(path) == size);
  CHECK(fs::last_write_time(path) == before);
}
