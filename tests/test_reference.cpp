// Reference signals and the sampled window the controller sees.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "mpc/common/error.hpp"
#include "mpc/sim/reference.hpp"

using namespace mpc;

namespace {
const std::vector<std::string> kStates = {"x", "x_dot", "theta", "theta_dot"};
}

TEST_CASE("sine reference drives one state and holds the others at base", "[reference]") {
  ReferenceConfig c;
  c.kind = "sine";
  c.state = "x";
  c.params = {{"amplitude", 0.3}, {"omega", 0.8}, {"phase", 0.1}};
  c.base = {9, 1, 2, 3};
  const auto ref = make_reference(c, kStates, 1);
  Eigen::VectorXd r(4);
  ref->state(1.7, r);
  CHECK(r(0) == Approx(9 + 0.3 * std::sin(0.8 * 1.7 + 0.1)));  // offset defaults to base
  CHECK(r(1) == 1);
  CHECK(r(3) == 3);
  Eigen::MatrixXd X(4, 21), U(1, 20);
  sample_window(*ref, 0.5, 0.01, X, U);
  for (int k = 0; k <= 20; ++k) CHECK(X(0, k) == Approx(9 + 0.3 * std::sin(0.8 * (0.5 + 0.01 * k) + 0.1)));
  CHECK(U.norm() == 0.0);
}

TEST_CASE("step reference switches at its time", "[reference]") {
  ReferenceConfig c;
  c.kind = "step";
  c.state = "theta";
  c.params = {{"size", 2.0}, {"time", 1.0}};
  const auto ref = make_reference(c, kStates, 1);
  Eigen::VectorXd r(4);
  ref->state(0.999, r);
  CHECK(r(2) == 0.0);
  ref->state(1.0, r);
  CHECK(r(2) == 2.0);
}

TEST_CASE("reference errors name the key", "[reference][bad-input]") {
  ReferenceConfig c;
  c.kind = "spiral-of-doom";
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.kind") && Catch::Contains("sine"));
  c.kind = "sine";
  c.state = "x";
  c.params = {{"amplitude", 1}};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.omega") && Catch::Contains("required"));
  c.params = {{"amplitude", 1}, {"omega", 1}, {"frequency", 3}};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.frequency"));
  c.params = {{"amplitude", 1}, {"omega", 1}};
  c.state = "y";
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.state") && Catch::Contains("x_dot"));
  c.state = "x";
  c.base = {1, 2};
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.base") && Catch::Contains("expected 4"));
  c.base.clear();
  c.params["omega"] = std::nan("");
  CHECK_THROWS_AS(make_reference(c, kStates, 1), InputError);
}

TEST_CASE("ramp, square and sawtooth references", "[reference]") {
  Eigen::VectorXd r(4);
  ReferenceConfig c;
  c.state = "x";
  c.kind = "ramp";
  c.params = {{"slope", 0.1}, {"time", 1.0}, {"final", 0.25}};
  auto ref = make_reference(c, kStates, 1);
  ref->state(0.5, r);
  CHECK(r(0) == 0.0);
  ref->state(2.0, r);
  CHECK(r(0) == Approx(0.1));
  ref->state(10.0, r);
  CHECK(r(0) == Approx(0.25));  // held at final
  c.kind = "square";
  c.params = {{"amplitude", 2}, {"period", 4}};
  ref = make_reference(c, kStates, 1);
  ref->state(1.0, r);
  CHECK(r(0) == 2);
  ref->state(3.0, r);
  CHECK(r(0) == -2);
  c.kind = "sawtooth";
  ref = make_reference(c, kStates, 1);
  ref->state(0.0, r);
  CHECK(r(0) == Approx(-2));
  ref->state(3.0, r);
  CHECK(r(0) == Approx(1));
  c.params["period"] = 0;
  CHECK_THROWS_WITH(make_reference(c, kStates, 1), Catch::Contains("reference.period"));
}

// ---------------------------------------------------------------------------------------------
// Path kinds (circle, spiral, out_and_back, racetrack) and CSV tables.
// ---------------------------------------------------------------------------------------------

namespace {
const std::vector<std::string> kDrone = {"x", "y", "z", "vx", "vy", "vz", "phi", "theta"};
constexpr double kPi = 3.14159265358979323846;

Eigen::VectorXd eval(const Reference& ref, double t, int nx = 8) {
  Eigen::VectorXd r(nx);
  ref.state(t, r);
  return r;
}

/// Central difference of state i at t.
double derivative(const Reference& ref, double t, int i, int nx = 8) {
  const double h = 1e-6;
  return (eval(ref, t + h, nx)(i) - eval(ref, t - h, nx)(i)) / (2 * h);
}

ReferenceConfig path(const std::string& kind, std::vector<std::string> states, std::map<std::string, double> params) {
  ReferenceConfig c;
  c.kind = kind;
  c.states = std::move(states);
  c.params = std::move(params);
  return c;
}

std::string scratch_dir() {
  const std::string dir = std::string(MPC_BINARY_DIR) + "/test_reference_csv";
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes `text` to <scratch>/<name> and returns the full path.
std::string write_csv(const std::string& name, const std::string& text) {
  const std::string p = scratch_dir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

ReferenceConfig csv_config(const std::string& file) {
  ReferenceConfig c;
  c.kind = "csv";
  c.file = file;
  return c;
}
}  // namespace

TEST_CASE("circle: constant radius, exact period, analytic velocities", "[reference][path]") {
  const double R = 1.0, T = 8.0, cx = 0.5, cy = -0.25, t0 = 1.0;
  ReferenceConfig c = path("circle", {"x", "y", "vx", "vy"},
                           {{"radius", R}, {"period", T}, {"center_x", cx}, {"center_y", cy}, {"time", t0}});
  c.base = {0, 0, 2, 0, 0, 0, 0.1, 0.2};
  const auto ref = make_reference(c, kDrone, 3);
  // Hand computation: theta = 2 pi (t - t0) / T; a quarter period after the start, (cx, cy + R).
  const Eigen::VectorXd q = eval(*ref, t0 + T / 4);
  CHECK(q(0) == Approx(cx).margin(1e-12));
  CHECK(q(1) == Approx(cy + R));
  CHECK(q(3) == Approx(-R * 2 * kPi / T));  // vx = -R omega sin(pi/2)
  CHECK(q(4) == Approx(0).margin(1e-12));
  CHECK(q(2) == 2);  // z, phi, theta stay at base
  CHECK(q(6) == 0.1);
  CHECK(q(7) == 0.2);
  for (double t = t0; t < t0 + 2 * T; t += 0.37) {
    const Eigen::VectorXd r = eval(*ref, t);
    CHECK(std::hypot(r(0) - cx, r(1) - cy) == Approx(R).epsilon(1e-12));
    const Eigen::VectorXd r2 = eval(*ref, t + T);
    CHECK(r2(0) == Approx(r(0)).margin(1e-12));  // period exact
    CHECK(r2(1) == Approx(r(1)).margin(1e-12));
    if (t > t0 + 1e-3) {
      CHECK(r(3) == Approx(derivative(*ref, t, 0)).margin(1e-6));
      CHECK(r(4) == Approx(derivative(*ref, t, 1)).margin(1e-6));
    }
  }
  // Before the start: rests at the start point (phase 0: +x of the centre), velocity zero.
  const Eigen::VectorXd r0 = eval(*ref, 0.0);
  CHECK(r0(0) == Approx(cx + R));
  CHECK(r0(1) == Approx(cy));
  CHECK(r0(3) == 0);
  CHECK(r0(4) == 0);
  // omega < 0 runs clockwise; phase moves the start point; positions only leave vx, vy at base.
  c = path("circle", {"x", "y"}, {{"radius", 2}, {"omega", -0.5}, {"phase", kPi / 2}});
  c.base = {0, 0, 0, 7, 7, 0, 0, 0};
  const auto cw = make_reference(c, kDrone, 3);
  const Eigen::VectorXd a = eval(*cw, 0.0), b = eval(*cw, kPi);  // quarter turn clockwise
  CHECK(a(0) == Approx(0).margin(1e-12));
  CHECK(a(1) == Approx(2));
  CHECK(b(0) == Approx(2));
  CHECK(b(1) == Approx(0).margin(1e-12));
  CHECK(b(3) == 7);
  CHECK(b(4) == 7);
}

TEST_CASE("spiral rises at climb_rate on a circle", "[reference][path]") {
  const auto ref = make_reference(path("spiral", {"x", "y", "z", "vx", "vy", "vz"},
                                       {{"radius", 1.5}, {"omega", 0.4}, {"climb_rate", 0.2}, {"center_z", 1.0}}),
                                  kDrone, 3);
  for (double t = 0.1; t < 20; t += 0.9) {
    const Eigen::VectorXd r = eval(*ref, t);
    CHECK(std::hypot(r(0), r(1)) == Approx(1.5));
    CHECK(r(0) == Approx(1.5 * std::cos(0.4 * t)));
    CHECK(r(2) == Approx(1.0 + 0.2 * t));
    CHECK(r(3) == Approx(derivative(*ref, t, 0)).margin(1e-6));
    CHECK(r(4) == Approx(derivative(*ref, t, 1)).margin(1e-6));
    CHECK(r(5) == Approx(0.2));
  }
  const Eigen::VectorXd r = eval(*ref, 2 * kPi / 0.4);  // one revolution: back above the start, 2 pi/omega climb
  CHECK(r(0) == Approx(1.5));
  CHECK(r(1) == Approx(0).margin(1e-9));
  CHECK(r(2) == Approx(1.0 + 0.2 * 2 * kPi / 0.4));
}

TEST_CASE("out_and_back: out, dwell, back, symmetric in time", "[reference][path]") {
  // 1 axis: distance 2 at 0.5 m/s (4 s each way), dwell 1 s, from t = 1 s; start at base x = 0.3.
  ReferenceConfig c = path("out_and_back", {"x"}, {{"distance", 2}, {"speed", 0.5}, {"dwell", 1}, {"time", 1}});
  c.base = {0.3, 0, 0, 0};
  auto ref = make_reference(c, kStates, 1);
  CHECK(eval(*ref, 0.5, 4)(0) == Approx(0.3));
  CHECK(eval(*ref, 3.0, 4)(0) == Approx(0.3 + 1.0));  // 2 s out
  CHECK(eval(*ref, 5.5, 4)(0) == Approx(2.3));        // dwelling
  CHECK(eval(*ref, 8.0, 4)(0) == Approx(2.3 - 1.0));  // 2 s back
  CHECK(eval(*ref, 20.0, 4)(0) == Approx(0.3));       // rests at the start
  const double mid = 1 + 4 + 0.5;
  for (double a = 0; a < 7; a += 0.31) CHECK(eval(*ref, mid + a, 4)(0) == Approx(eval(*ref, mid - a, 4)(0)));
  // 1 axis with its velocity (x, x_dot).
  c.states = {"x", "x_dot"};
  c.params["axes"] = 1;
  ref = make_reference(c, kStates, 1);
  CHECK(eval(*ref, 3.0, 4)(1) == Approx(0.5));
  CHECK(eval(*ref, 5.5, 4)(1) == 0);
  CHECK(eval(*ref, 8.0, 4)(1) == Approx(-0.5));
  CHECK(eval(*ref, 20.0, 4)(1) == 0);
  // 2 axes with a heading of 90 degrees: moves along +y only.
  ref = make_reference(
      path("out_and_back", {"x", "y", "vx", "vy"}, {{"distance", 3}, {"speed", 1}, {"heading", kPi / 2}}), kDrone, 3);
  const Eigen::VectorXd r = eval(*ref, 1.5);
  CHECK(r(0) == Approx(0).margin(1e-12));
  CHECK(r(1) == Approx(1.5));
  CHECK(r(4) == Approx(derivative(*ref, 1.5, 1)).margin(1e-6));
  CHECK(eval(*ref, 4.5)(1) == Approx(1.5));
  CHECK(eval(*ref, 4.5)(4) == Approx(-1));
}

TEST_CASE("racetrack: 6 m x 3 m stadium, total length, abrupt stop", "[reference][path]") {
  const double speed = 2.0, laps = 2.0, t0 = 0.5;
  const auto ref = make_reference(
      path("racetrack", {"x", "y", "vx", "vy"}, {{"speed", speed}, {"laps", laps}, {"time", t0}, {"start_x", 1}}),
      kDrone, 3);
  const double lap = 2 * 3.0 + kPi * 3.0;  // two 3 m straights, two semicircles of radius 1.5 m
  const double T = laps * lap / speed;
  double length = 0, xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  Eigen::VectorXd prev = eval(*ref, 0);
  const double h = 1e-3;
  for (double t = h; t < T + 2; t += h) {
    const Eigen::VectorXd r = eval(*ref, t);
    length += std::hypot(r(0) - prev(0), r(1) - prev(1));
    xmin = std::min(xmin, r(0));
    xmax = std::max(xmax, r(0));
    ymin = std::min(ymin, r(1));
    ymax = std::max(ymax, r(1));
    prev = r;
  }
  CHECK(length == Approx(laps * lap).epsilon(1e-6));
  CHECK(xmax - xmin == Approx(6).epsilon(1e-6));  // length
  CHECK(ymax - ymin == Approx(3).epsilon(1e-6));  // width
  CHECK(xmin == Approx(1 - 1.5).epsilon(1e-6));   // start of the first straight at (1, 0)
  CHECK(ymin == Approx(0).margin(1e-9));
  // Known points: end of the first straight, top of the far semicircle, the start after each lap.
  CHECK(eval(*ref, t0 + 3.0 / speed)(0) == Approx(4));
  const Eigen::VectorXd apex = eval(*ref, t0 + (3.0 + kPi * 1.5 / 2) / speed);
  CHECK(apex(0) == Approx(4 + 1.5));
  CHECK(apex(1) == Approx(1.5));
  CHECK(apex(3) == Approx(0).margin(1e-9));
  CHECK(apex(4) == Approx(speed));
  // Velocities = numerical derivative of positions, speed constant while running.
  for (double t = t0 + 0.013; t < t0 + T - 0.01; t += 0.29) {
    const Eigen::VectorXd r = eval(*ref, t);
    CHECK(std::hypot(r(3), r(4)) == Approx(speed));
    CHECK(r(3) == Approx(derivative(*ref, t, 0)).margin(1e-5));
    CHECK(r(4) == Approx(derivative(*ref, t, 1)).margin(1e-5));
  }
  // Abrupt stop: full speed just before the end, then the end point (the start after whole laps) at rest.
  const Eigen::VectorXd before = eval(*ref, t0 + T - 1e-3), after = eval(*ref, t0 + T + 1e-3), late = eval(*ref, 100);
  CHECK(std::hypot(before(3), before(4)) == Approx(speed));
  CHECK(after(3) == 0);
  CHECK(after(4) == 0);
  CHECK(late(0) == Approx(1).margin(1e-9));
  CHECK(late(1) == Approx(0).margin(1e-9));
  // Half a lap stops at the far end of the second straight's start: (start_x + 3, 3).
  const auto half = make_reference(path("racetrack", {"x", "y"}, {{"speed", 1}, {"laps", 0.5}}), kDrone, 3);
  CHECK(eval(*half, 50)(0) == Approx(3));
  CHECK(eval(*half, 50)(1) == Approx(3));
}

TEST_CASE("path kinds: errors say which states they need", "[reference][path][bad-input]") {
  ReferenceConfig c;
  c.kind = "circle";
  c.state = "x";
  c.params = {{"radius", 1}, {"period", 1}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3),
                    Catch::Contains("reference.states: circle drives 2 states (x, y) or 4 (x, y, vx, vy), got 1"));
  c.state.clear();
  c.states = {"x", "y", "z"};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3),
                    Catch::Contains("circle drives 2 states") && Catch::Contains("got 3"));
  c.states = {"x", "q"};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.states[1]") && Catch::Contains("vz"));
  c.states = {"x", "x"};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("twice"));
  c.states = {"x", "y"};
  c.params = {{"radius", 1}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.period") && Catch::Contains("omega"));
  c.params = {{"radius", 1}, {"period", 2}, {"omega", 3}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("not both"));
  c.params = {{"radius", -1}, {"period", 2}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.radius") && Catch::Contains("> 0"));
  c.params = {{"radius", 1}, {"period", 2}, {"climb_rate", 1}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3),
                    Catch::Contains("reference.climb_rate") && Catch::Contains("center_x"));
  c.kind = "spiral";
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3),
                    Catch::Contains("spiral drives 3 states (x, y, z) or 6 (x, y, z, vx, vy, vz), got 2"));
  c.kind = "racetrack";
  c.params = {{"speed", 1}, {"width", 7}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.width") && Catch::Contains("length"));
  c.params = {{"speed", 1}};
  c.file = "track.csv";
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.file") && Catch::Contains("csv"));
  c.file.clear();
  c.kind = "out_and_back";
  c.states = {"x", "y", "z"};
  c.params = {{"distance", 1}, {"speed", 1}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("out_and_back drives 1 state (x)"));
  c.states = {"x"};
  c.params["heading"] = 1;
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.heading"));
  // A scalar kind given several states.
  c = ReferenceConfig{};
  c.kind = "sine";
  c.states = {"x", "y"};
  c.params = {{"amplitude", 1}, {"omega", 1}};
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("reference.states") && Catch::Contains("one state"));
  c.states = {"y"};  // one listed state is the same as `state: y`
  CHECK(eval(*make_reference(c, kDrone, 3), kPi / 2)(1) == Approx(1));
  // Unknown kind lists every kind.
  c.kind = "lissajous";
  CHECK_THROWS_WITH(make_reference(c, kDrone, 3), Catch::Contains("circle") && Catch::Contains("spiral") &&
                                                      Catch::Contains("out_and_back") && Catch::Contains("racetrack") &&
                                                      Catch::Contains("csv"));
}

TEST_CASE("reference_kind_info lists every kind with its parameter names", "[reference]") {
  const auto kinds = reference_kinds();
  for (const char* k : {"constant", "sine", "step", "ramp", "square", "sawtooth", "circle", "spiral", "out_and_back",
                        "racetrack", "csv"})
    CHECK(std::find(kinds.begin(), kinds.end(), k) != kinds.end());
  REQUIRE(reference_kind_info().size() == kinds.size());
  auto params_of = [](const std::string& kind) {
    for (const auto& k : reference_kind_info())
      if (k.kind == kind) return k.param_names();
    return std::vector<std::string>{};
  };
  const auto circle = params_of("circle");
  for (const char* p : {"radius", "period", "omega", "center_x", "center_y", "phase", "time"})
    CHECK(std::find(circle.begin(), circle.end(), p) != circle.end());
  const auto track = params_of("racetrack");
  for (const char* p : {"length", "width", "speed", "laps"})
    CHECK(std::find(track.begin(), track.end(), p) != track.end());
  for (const auto& k : reference_kind_info())
    for (const auto& p : k.params) CHECK(!p.description.empty());
}

TEST_CASE("csv reference: linear interpolation, ends held, paths relative to the session", "[reference][csv]") {
  write_csv("traj.csv", "t, x, theta\n0, 0, 1\n1, 2, 1\n3, 2, -1\n");
  ReferenceConfig c = csv_config("traj.csv");
  c.base = {5, 6, 7, 8};
  const auto ref = make_reference(c, kStates, 1, scratch_dir());
  Eigen::VectorXd r = eval(*ref, 0.25, 4);
  CHECK(r(0) == Approx(0.5));
  CHECK(r(2) == Approx(1));
  CHECK(r(1) == 6);  // not in the file: base
  CHECK(r(3) == 8);
  r = eval(*ref, 2.5, 4);
  CHECK(r(0) == Approx(2));
  CHECK(r(2) == Approx(-0.5));
  CHECK(eval(*ref, 1.0, 4)(0) == Approx(2));    // on a sample
  CHECK(eval(*ref, -4.0, 4)(0) == Approx(0));   // held before the first sample
  CHECK(eval(*ref, 99.0, 4)(2) == Approx(-1));  // and after the last
  // `time` shifts the file; an absolute path ignores source_dir.
  c.file = scratch_dir() + "/traj.csv";
  c.params = {{"time", 10}};
  const auto shifted = make_reference(c, kStates, 1, "/nonexistent");
  CHECK(eval(*shifted, 10.25, 4)(0) == Approx(0.5));
}

TEST_CASE("csv reference: bad files give file:line and column", "[reference][csv][bad-input]") {
  const std::string dir = scratch_dir();
  auto error_of = [&](const std::string& name, const std::string& text) {
    write_csv(name, text);
    try {
      make_reference(csv_config(name), kStates, 1, dir);
    } catch (const InputError& e) {
      CHECK(e.where() == "reference.file");
      return std::string(e.what());
    }
    FAIL("no error for " << name);
    return std::string();
  };
  const std::string p = dir + "/";
  std::string e = error_of("short_row.csv", "t,x,theta\n0,0,0\n1,1\n2,2,2\n");  // a missing column in a row
  CHECK_THAT(e, Catch::Contains(p + "short_row.csv:3") && Catch::Contains("expected 3 fields"));
  e = error_of("time_only.csv", "t\n0\n1\n");  // no state column at all
  CHECK_THAT(e, Catch::Contains(p + "time_only.csv:1") && Catch::Contains("at least one data column"));
  e = error_of("backwards.csv", "t,x\n0,0\n2,1\n1,2\n");
  CHECK_THAT(e, Catch::Contains(p + "backwards.csv:4") && Catch::Contains("time must increase"));
  e = error_of("nan.csv", "t,x,theta\n0,0,0\n1,NaN,0\n");
  CHECK_THAT(e, Catch::Contains(p + "nan.csv:3") && Catch::Contains("column 2 'x'") && Catch::Contains("missing"));
  e = error_of("empty_field.csv", "t,x,theta\n0,0,0\n1,1,\n");
  CHECK_THAT(e, Catch::Contains("empty_field.csv:3") && Catch::Contains("column 3 'theta'"));
  e = error_of("unknown.csv", "t,x,height\n0,0,0\n");
  CHECK_THAT(
      e, Catch::Contains(p + "unknown.csv:1") && Catch::Contains("column 3 'height'") && Catch::Contains("theta_dot"));
  e = error_of("text.csv", "t,x\n0,zero\n");
  CHECK_THAT(e, Catch::Contains("text.csv:2") && Catch::Contains("column 2 'x'") && Catch::Contains("not a number"));
  e = error_of("header_only.csv", "t,x\n");
  CHECK_THAT(e, Catch::Contains("header_only.csv:1") && Catch::Contains("no samples"));
  e = error_of("cut.csv", "t,x,theta\n0,0,0\n1,1");
  CHECK_THAT(e, Catch::Contains("cut.csv:3") && Catch::Contains("cut off"));
  // A file that does not exist, a csv without file, a csv with states.
  CHECK_THROWS_WITH(make_reference(csv_config("nowhere.csv"), kStates, 1, dir),
                    Catch::Contains("reference.file") && Catch::Contains(p + "nowhere.csv"));
  CHECK_THROWS_WITH(make_reference(csv_config(""), kStates, 1), Catch::Contains("reference.file: required"));
  ReferenceConfig c = csv_config("traj.csv");
  c.state = "x";
  CHECK_THROWS_WITH(make_reference(c, kStates, 1, dir),
                    Catch::Contains("reference.state") && Catch::Contains("column names"));
}
