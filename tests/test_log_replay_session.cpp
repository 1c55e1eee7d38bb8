// Replaying logs through a session (replay_log: its estimator, then its MPC on the estimates),
// the shipped logs in sessions/logs/ against their simulated truth, the log generator, and the
// bad logs in tests/data/bad_logs/.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <sstream>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/common/log.hpp"
#include "mpc/io/log_replay.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "test_helpers.hpp"

namespace {

using mpc::test::source_path;

mpc::Scenario replay_scenario() {
  return mpc::build_scenario(mpc::load_session(source_path("sessions/tumbller_replay.yaml")));
}

mpc::Log shipped_log() { return mpc::read_log_csv(source_path("sessions/logs/tumbller_imu.csv")); }

/// Row of a log column (REQUIREs that it exists).
Eigen::VectorXd column(const mpc::Log& log, const std::string& name) {
  const int c = log.column_index(name);
  REQUIRE(c >= 0);
  return log.data.row(c).transpose();
}

double rms(const Eigen::VectorXd& e) { return std::sqrt(e.squaredNorm() / static_cast<double>(e.size())); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const mpc::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("shipped Tumbller IMU log: estimate close to the truth, every corrupted sample dropped", "[log-replay]") {
  const mpc::Scenario sc = replay_scenario();
  const mpc::Log log = shipped_log();
  const mpc::LogReplayReport r = mpc::replay_log(log, sc);
  REQUIRE(r.samples == log.samples());
  REQUIRE(r.samples >= 500);
  CHECK(r.missing_values == 0);
  CHECK_FALSE(r.truncated_last_line);
  CHECK(r.warnings.empty());

  // The corruptions the generator injected (true_spike) are exactly the samples the gate dropped.
  const Eigen::VectorXd spike = column(log, "true_spike");
  const int injected = static_cast<int>(spike.sum());
  CHECK(injected >= 5);
  CHECK(r.dropped == injected);
  CHECK(r.dropped_missing == 0);
  for (int k = 0; k < r.samples; ++k) {
    INFO("sample " << k);
    CHECK((r.accepted[k] == 0) == (spike(k) == 1.0));
  }
  // The raw a_z of those samples is at 0 or below; otherwise in the upright band.
  const Eigen::VectorXd az = column(log, "az_raw");
  for (int k = 0; k < r.samples; ++k) {
    if (spike(k) == 1.0)
      CHECK(az(k) <= 0.0);
    else
      CHECK((az(k) > 16500 && az(k) < 18500));
  }

  // Estimation error against the simulated truth (after a 0.5 s start-up).
  const int skip = 50;
  // Measured about 5e-5 m, 1.1e-3 m/s, 2.0e-3 rad, 1.1e-2 rad/s (max 1.4e-4, 3.5e-3, 3.9e-3, 3.5e-2).
  const double rmse_bound[] = {5e-4, 5e-3, 5e-3, 2e-2};  // m, m/s, rad, rad/s
  const double max_bound[] = {1e-3, 1.5e-2, 1e-2, 6e-2};
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd truth = column(log, "true_" + r.state_names[i]);
    const Eigen::VectorXd err = (r.x_hat.row(i).transpose() - truth).tail(r.samples - skip);
    INFO(r.state_names[i] << ": rmse " << rms(err) << ", max " << err.cwiseAbs().maxCoeff());
    CHECK(rms(err) < rmse_bound[i]);
    CHECK(err.cwiseAbs().maxCoeff() < max_bound[i]);
  }
  // Better than the raw tilt from the accelerometer.
  const Eigen::VectorXd th_true = column(log, "true_theta"), th_acc = column(log, "theta_acc");
  Eigen::VectorXd raw_err(r.samples - injected), est_err(r.samples - injected);
  for (int k = 0, j = 0; k < r.samples; ++k)
    if (spike(k) == 0.0) {
      raw_err(j) = th_acc(k) - th_true(k);
      est_err(j++) = r.x_hat(2, k) - th_true(k);
    }
  CHECK(rms(est_err) < 0.7 * rms(raw_err));

  // Same tuning as the robot's: the re-run MPC reproduces the logged command (exactly with the
  // solver build that made the log; within the solver tolerance after solver changes).
  REQUIRE(r.inputs.size() == 1);
  CHECK(r.inputs[0].name == "F");
  CHECK(r.inputs[0].column == "u");
  CHECK(r.inputs[0].samples == r.samples);
  CHECK(r.inputs[0].max_abs < 1e-3);
  CHECK(r.mpc_fallbacks == 0);
}

TEST_CASE("replay with a new tuning reports the command difference; without the gate the spikes get in",
          "[log-replay]") {
  mpc::Session s = mpc::load_session(source_path("sessions/tumbller_replay.yaml"));
  const mpc::Log log = shipped_log();
  s.controller.R(0, 0) = 1.0;  // ten times the input weight: a gentler controller
  const mpc::LogReplayReport r = mpc::replay_log(log, mpc::build_scenario(s));
  REQUIRE(r.inputs.size() == 1);
  CHECK(r.inputs[0].rms > 1e-3);
  CHECK(r.inputs[0].max_abs >= r.inputs[0].rms);
  CHECK(r.inputs[0].max_time >= 0.0);
  // The estimate does not depend on the tuning (it runs on the logged commands).
  const mpc::LogReplayReport r0 = mpc::replay_log(log, replay_scenario());
  CHECK(r.x_hat.isApprox(r0.x_hat));

  s.estimator.gate_probability = 0.0;
  const mpc::LogReplayReport open = mpc::replay_log(log, mpc::build_scenario(s));
  CHECK(open.dropped == 0);
  const Eigen::VectorXd th_true = column(log, "true_theta");
  const double worst_open = (open.x_hat.row(2).transpose() - th_true).cwiseAbs().maxCoeff();
  const double worst_gated = (r0.x_hat.row(2).transpose() - th_true).cwiseAbs().maxCoeff();
  INFO("theta max error: open " << worst_open << ", gated " << worst_gated);
  CHECK(worst_open > 3 * worst_gated);
}

TEST_CASE("the generator is reproducible and records its corruptions", "[log-replay]") {
  const mpc::Scenario sc = replay_scenario();
  mpc::LogGenerationSettings g;
  g.seed = 1;
  const mpc::GeneratedLog a = mpc::generate_log(sc, g);
  // The shipped log was made with seed 1: the same corruption positions.
  const mpc::Log log = shipped_log();
  const Eigen::VectorXd spike = column(log, "true_spike");
  std::vector<int> shipped;
  for (int k = 0; k < spike.size(); ++k)
    if (spike(k) == 1.0) shipped.push_back(k);
  CHECK(a.spike_samples == shipped);
  CHECK(a.samples == log.samples());
  // Bit for bit the same text for the same seed; another seed differs.
  CHECK(mpc::generate_log(sc, g).csv == a.csv);
  g.seed = 2;
  const mpc::GeneratedLog b = mpc::generate_log(sc, g);
  CHECK(b.csv != a.csv);
  CHECK(b.spike_samples != a.spike_samples);
  // Its own replay drops exactly those samples.
  const mpc::LogReplayReport r = mpc::replay_log(mpc::parse_log_csv(b.csv, "generated"), sc);
  CHECK(r.dropped == static_cast<int>(b.spike_samples.size()));
  for (int k : b.spike_samples) CHECK(r.accepted[k] == 0);
  REQUIRE(r.inputs.size() == 1);
  CHECK(r.inputs[0].max_abs < 1e-9);
  // No corruption asked: nothing dropped.
  g.spike_rate = 0.0;
  g.duration = 2.0;
  const mpc::GeneratedLog c = mpc::generate_log(sc, g);
  CHECK(c.spike_samples.empty());
  CHECK(c.samples == 200);
  CHECK(mpc::replay_log(mpc::parse_log_csv(c.csv, "generated"), sc).dropped == 0);
}

TEST_CASE("bad logs: clear errors or counts, never a crash", "[log-replay][bad-input]") {
  const mpc::Scenario sc = replay_scenario();
  const std::string dir = source_path("tests/data/bad_logs/");

  // A mapped column is missing: the error names it and the mapping key.
  const mpc::Log missing = mpc::read_log_csv(dir + "missing_column.csv");
  const std::string e1 = error_of([&] { (void)mpc::replay_log(missing, sc); });
  CHECK_THAT(e1, Catch::Contains("'theta_acc' not in the log") && Catch::Contains("estimator.log.measurement[1]") &&
                     Catch::Contains("missing_column.csv:1"));

  // Time goes backwards: the reader refuses it, naming the line.
  const std::string e2 = error_of([&] { (void)mpc::read_log_csv(dir + "nonmonotonic_time.csv"); });
  CHECK_THAT(e2, Catch::Contains("nonmonotonic_time.csv:") && Catch::Contains("time must increase"));

  // NaN / empty entries in mapped columns: those samples are dropped and counted.
  const mpc::Log nan = mpc::read_log_csv(dir + "nan_values.csv");
  const mpc::LogReplayReport rn = mpc::replay_log(nan, sc);
  CHECK(rn.missing_values == 3);
  CHECK(rn.dropped_missing == 2);  // two samples with a NaN measurement
  CHECK(rn.held_inputs == 1);      // one missing command, held
  CHECK(rn.inputs[0].samples == rn.samples - 1);
  CHECK(rn.x_hat.allFinite());

  // A cut-off last line is dropped and flagged.
  const mpc::Log cut = mpc::read_log_csv(dir + "truncated.csv");
  CHECK(cut.truncated_last_line);
  const mpc::LogReplayReport rc = mpc::replay_log(cut, sc);
  CHECK(rc.truncated_last_line);
  CHECK(rc.x_hat.allFinite());

  // A session without an estimator cannot replay.
  const mpc::Session replay_session = mpc::load_session(source_path("sessions/tumbller_replay.yaml"));
  mpc::Session none = replay_session;
  none.estimator.kind = "none";
  const mpc::Log log = shipped_log();
  const std::string e3 = error_of([&] { (void)mpc::replay_log(log, mpc::build_scenario(none)); });
  CHECK_THAT(e3, Catch::Contains("estimator.kind"));
  // A different time column name.
  mpc::Session tname = replay_session;
  tname.estimator.log.time = "time";
  CHECK_THAT(error_of([&] { (void)mpc::replay_log(log, mpc::build_scenario(tname)); }),
             Catch::Contains("time column is 't'"));
}

TEST_CASE("replay outputs: CSV columns and the plot trace", "[log-replay]") {
  const mpc::Scenario sc = replay_scenario();
  mpc::LogGenerationSettings g;
  g.duration = 0.5;
  const mpc::LogReplayReport r = mpc::replay_log(mpc::parse_log_csv(mpc::generate_log(sc, g).csv, "gen"), sc);
  std::ostringstream o;
  mpc::write_replay_csv(r, o);
  const mpc::Log back = mpc::parse_log_csv(o.str(), "replay.csv");
  CHECK(back.samples() == r.samples);
  CHECK(back.columns.size() == 4 + 4 + 1 + 1 + 1);
  CHECK(back.column_index("x_hat.theta") >= 0);
  CHECK(back.column_index("u_new.F") >= 0);
  CHECK(back.data.row(back.column_index("x_hat.x")).transpose().isApprox(r.x_hat.row(0).transpose()));
  const mpc::Trace tr = mpc::replay_trace(r);
  CHECK(tr.steps() == r.samples);
  CHECK(tr.nu == 2);
  CHECK(tr.input_names == std::vector<std::string>{"F logged", "F new"});
  CHECK(tr.u.row(1).isApprox(r.u_new.row(0)));
  CHECK(tr.x_ref.row(0).isApprox(r.x_ref.row(0)));
}
