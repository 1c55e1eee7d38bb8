// The session store under faults ([store]): concurrent writers, kill -9 in the middle of a
// write, a lock held past the wait, and files it must not or cannot use (truncated, damaged,
// read-only, a directory, a full file size limit). Each fault has its exact message.
#include <grp.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <thread>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/store.hpp"
#include "store_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using mpc::test::integrity;
using mpc::test::RawDb;
using mpc::test::refusal;
using mpc::test::revisions_without_run;
using mpc::test::TempDir;

namespace {

namespace fs = std::filesystem;

const std::string kYaml = "version: 1\nname: s\n";

std::string damaged(const std::string& path, const std::string& why) {
  return "store " + path + ": the store is damaged (" + why +
         "); it was left untouched; restore it from a backup, or pass a new file name with --store";
}

/// Runs `body` in a child process, which exits 0 when it returns true, 1 when false, 2 when it
/// throws (the message on stderr). The child never returns into the test runner.
pid_t spawn(const std::function<bool()>& body) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    int code = 2;
    try {
      code = body() ? 0 : 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child %d: %s\n", static_cast<int>(::getpid()), e.what());
    }
    ::_exit(code);
  }
  return pid;
}

/// The child's exit code, or 128 + the signal that ended it.
int wait_for(pid_t pid) {
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// What `body` returns, run in a child process under an unprivileged user when the tests run
/// as root (root writes whatever the permission bits say). "" when it could not be run so.
std::string as_unprivileged(const std::function<std::string()>& body) {
  int out[2];
  REQUIRE(::pipe(out) == 0);
  const pid_t pid = spawn([&] {
    ::close(out[0]);
    std::string text;
    if (::geteuid() == 0 && (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0)) {
      text = "cannot drop root privileges to run this test";
    } else {
      try {
        text = body();
      } catch (const std::exception& e) {
        text = e.what();
      }
    }
    return ::write(out[1], text.data(), text.size()) == static_cast<ssize_t>(text.size());
  });
  ::close(out[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t n; (n = ::read(out[0], buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(n));
  ::close(out[0]);
  CHECK(wait_for(pid) == 0);
  return text;
}

/// A store with `runs` revisions and runs whose traces fill many pages.
void fill(const std::string& path, int runs) {
  SessionStore store(path);
  for (int i = 0; i < runs; ++i) store.save_run("s", kYaml, "run " + std::to_string(i), "{}", std::string(8000, 'x'));
}

}  // namespace

TEST_CASE("several processes writing one store: every revision and run is stored", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("shared.db");  // created by whichever writer comes first
  constexpr int kWriters = 4, kEach = 15;
  std::vector<pid_t> children;
  for (int w = 0; w < kWriters; ++w) {
    children.push_back(spawn([&, w] {
      SessionStore store(path);
      for (int i = 0; i < kEach; ++i) {
        const std::string tag = std::to_string(w) + "." + std::to_string(i);
        store.save_run("shared", kYaml, "writer " + tag, "{\"tag\": \"" + tag + "\"}", "t\n" + tag + "\n");
      }
      return true;
    }));
  }
  for (const pid_t pid : children) CHECK(wait_for(pid) == 0);

  CHECK(integrity(path) == "ok");
  CHECK(revisions_without_run(path) == "0");
  SessionStore store(path);
  const auto revs = store.revisions("shared");
  REQUIRE(revs.size() == kWriters * kEach);
  CHECK_FALSE(revs[0].parent.has_value());
  for (std::size_t k = 1; k < revs.size(); ++k) {
    CHECK(revs[k].parent == revs[k - 1].id);  // the writes were serialized: each saw the one before
    REQUIRE(store.runs(revs[k].id).size() == 1);
  }
  CHECK(RawDb(path).text("SELECT count(DISTINCT metrics_json) FROM runs") == std::to_string(kWriters * kEach));
}

TEST_CASE("kill -9 in the middle of writes leaves a sound store, every revision with its run", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("killed.db");
  const std::string journal = path + "-journal";
  { SessionStore store(path); }
  std::mt19937 rng(20240607);
  // SQLite's journal header: written (over zeros) once the old pages are in the journal and
  // synced, before the first page of the store is overwritten. A journal with it is "hot".
  const std::string kJournalMagic("\xd9\xd5\x05\xf9\x20\xa1\x63\xd7", 8);
  const std::string recover = "store " + path + ": an interrupted write left " + journal +
                              ", which must be rolled back before the store can be read; commands that only read do "
                              "not write it: run a session once with --store " +
                              path + " to recover it";
  int hot = 0;
  long long stored = 0;
  for (int attempt = 0; attempt < 80 && hot < 4; ++attempt) {
    int ready[2];
    REQUIRE(::pipe(ready) == 0);
    const pid_t pid = spawn([&] {
      SessionStore store(path);
      const char c = 'r';
      if (::write(ready[1], &c, 1) != 1) return false;
      for (int i = 0;; ++i) store.save_run("s", kYaml, "loop " + std::to_string(i), "{}", std::string(60000, 'x'));
    });
    ::close(ready[1]);
    char c = 0;
    REQUIRE(::read(ready[0], &c, 1) == 1);
    ::close(ready[0]);
    std::this_thread::sleep_for(std::chrono::microseconds(1000 + rng() % 20000));
    ::kill(pid, SIGKILL);
    CHECK(wait_for(pid) == 128 + SIGKILL);

    if (fs::exists(journal) && read_file(journal).substr(0, 8) == kJournalMagic) {
      ++hot;  // killed while overwriting the store's pages
      // Reading alone cannot roll the half-done write back, and says how to recover.
      try {
        SessionStore reader(path, StoreAccess::read_only);
        FAIL("a read-only open of a store with a hot journal succeeded");
      } catch (const InputError& e) {
        CHECK(e.what() == recover);
      }
    }
    {
      SessionStore recovered(path);  // rolls the half-done write back on its first read
      CHECK(recovered.save_run("s", kYaml, "after a kill", "{}", "").run > 0);
    }
    CHECK_FALSE(fs::exists(journal));
    CHECK(integrity(path) == "ok");
    CHECK(revisions_without_run(path) == "0");
    const long long now = std::stoll(RawDb(path).text("SELECT count(*) FROM revisions"));
    CHECK(now >= stored);  // no committed revision was lost
    stored = now;
  }
  CHECK(hot >= 1);  // at least one kill landed while the store's pages were being overwritten
}

TEST_CASE("a store another connection holds past the wait is a BusyError that says so", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("busy.db");
  fill(path, 1);
  SessionStore store(path, StoreAccess::read_write, std::chrono::milliseconds(200));
  const std::string busy =
      "store " + path + ": busy: another process holds a lock on the store (waited 0.2 s); try again when it is done";
  const auto check_busy = [&](const std::function<void()>& call) {
    const auto start = std::chrono::steady_clock::now();
    try {
      call();
      FAIL("expected a BusyError");
    } catch (const BusyError& e) {
      CHECK(e.what() == busy);
    }
    CHECK(std::chrono::steady_clock::now() - start >= std::chrono::milliseconds(150));  // it did wait
  };

  {
    RawDb writer(path);
    writer.exec("BEGIN IMMEDIATE");  // another writer: this one queues, then gives up
    check_busy([&] { store.save_run("s", kYaml, "", "{}", ""); });
    CHECK(store.revisions("s").size() == 1);  // reading goes on meanwhile
    writer.exec("ROLLBACK");
  }
  {
    RawDb reader(path);
    reader.exec("BEGIN");
    CHECK(reader.text("SELECT count(*) FROM revisions") == "1");  // a reader in a long transaction
    check_busy([&] { store.save_run("s", kYaml, "", "{}", ""); });
    reader.exec("COMMIT");
  }
  {
    RawDb exclusive(path);
    exclusive.exec("BEGIN EXCLUSIVE");
    check_busy([&] { store.sessions(); });
    exclusive.exec("ROLLBACK");
  }
  CHECK(store.revisions("s").size() == 1);  // nothing half-stored
  CHECK(store.save_run("s", kYaml, "", "{}", "").revision > 0);
  CHECK(integrity(path) == "ok");
  CHECK(revisions_without_run(path) == "0");
}

TEST_CASE("a truncated store is called damaged and left as it is", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("cut.db");
  fill(path, 20);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  CHECK(refusal(path) == damaged(path, "SQLite: database disk image is malformed"));
  fs::resize_file(path, 60);  // cut inside the header, after the magic string
  CHECK(refusal(path) == damaged(path, "SQLite: database disk image is malformed"));
}

TEST_CASE("a damaged page inside a store is called damaged when it is read", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("page.db");
  fill(path, 20);
  const long long root = std::stoll(RawDb(path).text("SELECT rootpage FROM sqlite_master WHERE name = 'runs'"));
  const long long page = std::stoll(RawDb(path).text("PRAGMA page_size"));
  std::string bytes = read_file(path);
  std::fill_n(bytes.begin() + (root - 1) * page, page, '\xA5');
  write_file_atomic(path, bytes);
  CHECK(integrity(path) != "ok");

  SessionStore store(path);  // the first page and the schema are sound
  const std::int64_t rev = store.revisions("s").front().id;
  CHECK_THROWS_WITH(store.runs(rev), damaged(path, "SQLite: database disk image is malformed"));
  CHECK_THROWS_WITH(store.save_run("s", kYaml, "", "{}", ""),
                    damaged(path, "SQLite: database disk image is malformed"));
}

TEST_CASE("a directory at the store path is refused", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("studio.db");
  fs::create_directory(path);
  const std::string expected = "store " + path +
                               ": is a directory, not a store file; pass a file name with --store (for example " +
                               path + "/studio.db)";
  CHECK(refusal(path) == expected);
  CHECK(refusal(path, StoreAccess::read_only) == expected);
  CHECK(fs::is_directory(path));
  CHECK(fs::is_empty(path));
}

TEST_CASE("a read-only store file or folder is refused before any write, with the fix", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string file = dir.file("locked.db");
  fill(file, 1);
  REQUIRE(::chmod(file.c_str(), 0444) == 0);
  const std::string before = read_file(file);
  const std::string got = as_unprivileged([&] {
    std::string text;
    try {
      SessionStore store(file);
      text = "opened for writing";
    } catch (const InputError& e) {
      text = e.what();
    }
    SessionStore reader(file, StoreAccess::read_only);  // reading a read-only store is fine
    return text + " | sessions: " + std::to_string(reader.sessions().size());
  });
  CHECK(got == "store " + file +
                   ": cannot write: the file is read-only (no permission to write it); make it "
                   "writable (chmod u+w " +
                   file + ") or pass another file with --store | sessions: 1");
  CHECK(read_file(file) == before);

  // The file may be written but not its folder, where each write creates the journal.
  const fs::path folder = dir.path / "shelf";
  fs::create_directory(folder);
  const std::string shelved = (folder / "studio.db").string();
  fill(shelved, 1);
  REQUIRE(::chmod(shelved.c_str(), 0666) == 0);
  REQUIRE(::chmod(folder.c_str(), 0555) == 0);
  const std::string folder_got = as_unprivileged([&] {
    SessionStore store(shelved);
    return std::string("opened for writing");
  });
  ::chmod(folder.c_str(), 0755);
  CHECK(folder_got == "store " + shelved + ": cannot write: the folder " + folder.string() +
                          " is not writable (each write creates " + shelved +
                          "-journal there); make it writable, or pass a store in another folder with --store");
}

TEST_CASE("an I/O error while writing leaves the store as it was", "[store]") {
  TempDir dir("mpcstudio_store");
  const std::string path = dir.file("limited.db");
  fill(path, 2);
  SessionStore store(path);
  std::string error;
  try {
    const mpc::test::FileSizeLimit limit(fs::file_size(path) + 100);  // the write fails part-way
    store.save_run("s", kYaml, "", "{}", std::string(200000, 'y'));
  } catch (const InputError& e) {
    error = e.what();
  }
  CHECK(error == "store " + path +
                     ": I/O error (writing failed; SQLite: disk I/O error); the store was not changed; check the "
                     "disk and try again");
  CHECK(store.revisions("s").size() == 2);
  CHECK(integrity(path) == "ok");
  CHECK(revisions_without_run(path) == "0");
}
