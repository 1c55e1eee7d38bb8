// CSV log reader and estimator replay: each malformed log (a small CSV in a temp file) gives an
// error naming file, line and column; NaN samples are dropped and counted by the estimator;
// a cut-off last line is dropped with a flag; replay equals the hand-written loop.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "mpc/common/error.hpp"
#include "mpc/common/log.hpp"
#include "mpc/estimation/kalman.hpp"
#include "mpc/io/log_replay.hpp"

using namespace mpc;

namespace {

namespace fs = std::filesystem;

struct TempCsv {
  fs::path path;
  explicit TempCsv(const std::string& content) {
    std::random_device rd;
    path = fs::temp_directory_path() /
           ("mpcstudio-log-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()) + ".csv");
    std::ofstream(path, std::ios::binary) << content;
  }
  ~TempCsv() {
    std::error_code ec;
    fs::remove(path, ec);
  }
  std::string str() const { return path.string(); }
};

/// The error message of reading `content` as a log (empty if it parses).
std::string read_error(const TempCsv& f) {
  try {
    read_log_csv(f.str());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

KalmanFilter scalar_kf() {
  KalmanModel m;
  m.A = Eigen::MatrixXd::Identity(1, 1);
  m.B = Eigen::MatrixXd::Constant(1, 1, 0.1);
  m.H = Eigen::MatrixXd::Identity(1, 1);
  m.Q = Eigen::MatrixXd::Constant(1, 1, 1e-3);
  m.R = Eigen::MatrixXd::Constant(1, 1, 1e-2);
  return KalmanFilter(m);
}

}  // namespace

TEST_CASE("log reader parses a clean CSV", "[log]") {
  const TempCsv f("time, pos ,vel,cmd\r\n0.0,1.0,0.5,2\n0.1,1.05,0.5,-1e-1\n0.2,1.1,0.5,+3\n\n");
  const Log log = read_log_csv(f.str());
  CHECK(log.time_column == "time");
  REQUIRE(log.columns == std::vector<std::string>{"pos", "vel", "cmd"});
  REQUIRE(log.samples() == 3);
  CHECK(log.t(2) == 0.2);
  CHECK(log.data(0, 1) == 1.05);
  CHECK(log.data(2, 1) == -0.1);
  CHECK(log.data(2, 2) == 3.0);
  CHECK(log.lines == std::vector<int>{2, 3, 4});
  CHECK(log.column_index("vel") == 1);
  CHECK(log.column_index("nope") == -1);
  CHECK_FALSE(log.truncated_last_line);
  CHECK(log.missing_values == 0);
}

TEST_CASE("log reader errors name file, line and column", "[log][bad-input]") {
  {
    const TempCsv f("t,ax,az\n0,1,2\n0.1,1,2\n0.1,1,2\n");
    const std::string e = read_error(f);
    CHECK_THAT(e, Catch::Contains(f.str() + ":4") && Catch::Contains("column 1 't'") && Catch::Contains("increase"));
  }
  {
    const TempCsv f("t,ax,az\n0,1,2\n0.1,1,x1\n");
    const std::string e = read_error(f);
    CHECK_THAT(e, Catch::Contains(f.str() + ":3") && Catch::Contains("column 3 'az'") && Catch::Contains("'x1'"));
  }
  {
    const TempCsv f("t,ax,az\n0,1,2\n0.1,1\n0.2,1,2\n");  // short line in the middle: an error
    CHECK_THAT(read_error(f), Catch::Contains(f.str() + ":3") && Catch::Contains("expected 3 fields, got 2"));
  }
  {
    const TempCsv f("t,ax,az\n0,1,2\nnan,1,2\n");
    CHECK_THAT(read_error(f), Catch::Contains(f.str() + ":3") && Catch::Contains("column 1 't'"));
  }
  {
    const TempCsv f("t,ax,ax\n0,1,2\n");
    CHECK_THAT(read_error(f),
               Catch::Contains(f.str() + ":1") && Catch::Contains("column 3 'ax'") && Catch::Contains("duplicate"));
  }
  {
    const TempCsv f("");
    CHECK_THAT(read_error(f), Catch::Contains(f.str() + ":1") && Catch::Contains("header"));
  }
  {
    const TempCsv f("0,1,2\n0.1,1,2\n");
    CHECK_THAT(read_error(f), Catch::Contains(f.str() + ":1") && Catch::Contains("name the columns"));
  }
  CHECK_THROWS_WITH(read_log_csv("/nonexistent/log.csv"), Catch::Contains("/nonexistent/log.csv"));
}

TEST_CASE("a cut-off last line is dropped with a flag and a warning", "[log]") {
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, const std::string& m) {
    if (level == LogLevel::warning) warnings.push_back(m);
  });
  const TempCsv f("t,ax,az\n0,1,2\n0.1,1,2\n0.2,1");
  const Log log = read_log_csv(f.str());
  set_log_sink(nullptr);
  CHECK(log.samples() == 2);
  CHECK(log.truncated_last_line);
  REQUIRE(warnings.size() == 1u);
  CHECK_THAT(warnings[0], Catch::Contains(f.str() + ":4") && Catch::Contains("cut off"));
  // The same line with a newline is a complete (malformed) line: an error.
  const TempCsv g("t,ax,az\n0,1,2\n0.1,1,2\n0.2,1\n");
  CHECK_THAT(read_error(g), Catch::Contains(g.str() + ":4"));
}

TEST_CASE("replay: NaN samples are dropped and counted, missing mapped columns are errors", "[log][estimator]") {
  const TempCsv f("time,pos,cmd\n0.0,0.0,1\n0.1,0.1,1\n0.2,nan,1\n0.3,0.3,\n0.4,0.4,1\n0.5,,1\n0.6,0.6,1\n");
  const Log log = read_log_csv(f.str());
  CHECK(log.missing_values == 3);
  KalmanFilter kf = scalar_kf();
  kf.reset(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  const ReplayResult r = replay_estimator(log, {{"pos"}, {"cmd"}}, kf);
  CHECK(r.dropped == 2);
  CHECK(kf.dropped() == 2);
  CHECK(r.held_inputs == 1);
  CHECK(r.accepted == std::vector<char>{1, 1, 0, 1, 1, 0, 1});
  CHECK(r.estimate.allFinite());
  CHECK(r.dt_min == Approx(0.1));
  CHECK(r.dt_max == Approx(0.1));
  // Same as the loop written out (the input of sample 3 is held at 1).
  KalmanFilter ref = scalar_kf();
  ref.reset(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  const double pos[] = {0.0, 0.1, NAN, 0.3, 0.4, NAN, 0.6};
  Eigen::VectorXd u = Eigen::VectorXd::Ones(1), y(1);
  for (int k = 0; k < 7; ++k) {
    if (k > 0) ref.predict(u);
    y(0) = pos[k];
    ref.update(y);
    CHECK(r.estimate(0, k) == ref.estimate()(0));
  }
  KalmanFilter kf2 = scalar_kf();
  CHECK_THROWS_WITH(replay_estimator(log, {{"position"}, {"cmd"}}, kf2),
                    Catch::Contains(f.str() + ":1") && Catch::Contains("'position'") &&
                        Catch::Contains("measurement 0") && Catch::Contains("pos, cmd"));
  CHECK_THROWS_WITH(replay_estimator(log, {{"pos"}, {"u"}}, kf2), Catch::Contains("'u'") && Catch::Contains("input 0"));
  CHECK_THROWS_WITH(replay_estimator(log, {{"pos", "cmd"}, {}}, kf2), Catch::Contains("replay.measurement"));
}
