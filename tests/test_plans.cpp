// The plans a run records (Trace::write_plans_csv, the JSON's "plan"): read back as a user would.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/session/build_scenario.hpp"
#include "session_fixtures.hpp"
#include "test_helpers.hpp"

using namespace mpc;

namespace {

/// A CSV read back: the header's names and each row's fields as text.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

Csv read_csv(const std::string& text) {
  Csv csv;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  csv.header = split(line);
  while (std::getline(in, line)) csv.rows.push_back(split(line));
  return csv;
}

/// The rows of one control step: stage j's states (nx x (N+1)) and inputs (nu x N) as numbers.
struct PlanRead {
  Eigen::MatrixXd x, u;
  std::vector<double> t_stage;
  bool last_inputs_empty = true;
};

PlanRead plan_of_step(const Csv& csv, int step, int nx, int nu, int N) {
  PlanRead p;
  p.x.resize(nx, N + 1);
  p.u.resize(nu, N);
  const int first_state = csv.column("t_stage") + 1;
  int stages = 0;
  for (const auto& row : csv.rows) {
    if (std::stoi(row[0]) != step) continue;
    REQUIRE(static_cast<int>(row.size()) == first_state + nx + nu);
    const int j = std::stoi(row[2]);
    REQUIRE(j == stages);
    p.t_stage.push_back(std::stod(row[3]));
    for (int i = 0; i < nx; ++i) p.x(i, j) = std::stod(row[static_cast<std::size_t>(first_state + i)]);
    for (int i = 0; i < nu; ++i) {
      const std::string& f = row[static_cast<std::size_t>(first_state + nx + i)];
      if (j < N) {
        p.u(i, j) = std::stod(f);
      } else {
        p.last_inputs_empty = p.last_inputs_empty && f.empty();
      }
    }
    ++stages;
  }
  REQUIRE(stages == N + 1);
  return p;
}

}  // namespace

TEST_CASE("a plan read back from the CSV follows the model's recursion and starts with the applied input", "[plans]") {
  // An exact solver (interior point) on a user model written as inline matrices, and the
  // Tumbller (shipped model, with an affine term) on the same solver.
  Session linear = load_session(test::source_path("tests/data/linear_double_integrator.yaml"));
  Session tumbller = test::tumbller_sine_session();
  tumbller.controller.solver.name = "ipm";
  for (const Session* s : {&linear, &tumbller}) {
    INFO(s->name);
    const Scenario sc = build_scenario(*s);
    Simulator sim(sc);
    const Trace& tr = sim.run();
    std::ostringstream out;
    tr.write_plans_csv(out);
    const Csv csv = read_csv(out.str());

    const int nx = sc.problem.nx(), nu = sc.problem.nu(), N = sc.problem.horizon;
    std::vector<std::string> header{"step", "t", "stage", "t_stage"};
    for (const auto& n : sc.robot->state_names) header.push_back(n);
    for (const auto& n : sc.robot->input_names) header.push_back(n);
    CHECK(csv.header == header);
    CHECK(csv.rows.size() == static_cast<std::size_t>(tr.steps() * (N + 1)));

    const PlanRead p = plan_of_step(csv, 0, nx, nu, N);
    const LinearModel& md = sc.problem.model;
    for (int j = 0; j < N; ++j) {
      const Eigen::VectorXd next = md.A * p.x.col(j) + md.B * p.u.col(j) + md.c;
      CHECK((p.x.col(j + 1) - next).cwiseAbs().maxCoeff() < 1e-9);
      CHECK(p.t_stage[static_cast<std::size_t>(j)] == Approx(j * sc.problem.model.dt).margin(1e-12));
    }
    CHECK(p.last_inputs_empty);
    CHECK((p.x.col(0) - tr.x.col(0)).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((p.u.col(0) - tr.u.col(0)).cwiseAbs().maxCoeff() < 1e-9);  // the command applied at step 0
    // Every number reads back exactly: the file holds the trace's plan, not a rounding of it.
    CHECK(p.x == tr.predicted_states(0));
    CHECK(p.u == tr.predicted_inputs(0));
  }
}

TEST_CASE("plans of listed steps only, in the order given", "[plans]") {
  const Scenario sc = build_scenario(load_session(test::source_path("tests/data/linear_double_integrator.yaml")));
  Simulator sim(sc);
  const Trace& tr = sim.run();
  std::ostringstream out;
  tr.write_plans_csv(out, parse_step_list("50, 0,199", tr.steps(), "--plan-steps"));
  const Csv csv = read_csv(out.str());
  const int N = tr.horizon;
  REQUIRE(csv.rows.size() == static_cast<std::size_t>(3 * (N + 1)));
  CHECK(csv.rows[0][0] == "50");
  CHECK(csv.rows[static_cast<std::size_t>(N + 1)][0] == "0");
  CHECK(csv.rows[static_cast<std::size_t>(2 * (N + 1))][0] == "199");
  CHECK(std::stod(csv.rows[0][1]) == Approx(50 * tr.dt));
  const PlanRead p = plan_of_step(csv, 199, tr.nx, tr.nu, N);
  CHECK(p.x == tr.predicted_states(199));
}

TEST_CASE("bad plan steps name the option and the valid range", "[plans]") {
  CHECK(parse_step_list("0,50,100", 200, "--plan-steps") == std::vector<int>{0, 50, 100});
  const auto message = [](const std::string& text, int steps) {
    try {
      parse_step_list(text, steps, "--plan-steps");
    } catch (const InputError& e) {
      CHECK(e.where() == "--plan-steps");
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message("0,x", 200),
             Catch::Contains("expected comma-separated control steps in 0..199") && Catch::Contains("got 'x'"));
  CHECK_THAT(message("1.5", 200), Catch::Contains("got '1.5'"));
  CHECK_THAT(message("0,", 200), Catch::Contains("got ''"));
  CHECK_THAT(message("", 200), Catch::Contains("expected comma-separated"));
  CHECK_THAT(message("200", 200), Catch::Contains("step 200 is out of range; expected 0..199"));
  CHECK_THAT(message("-1", 200), Catch::Contains("step -1 is out of range"));
  CHECK_THROWS_AS(
      [] {
        Trace tr;
        tr.resize(3, 1, 1, 2);
        std::ostringstream out;
        tr.write_plans_csv(out, {3});
      }(),
      InputError);
}

TEST_CASE("the metrics JSON carries step 0's plan", "[plans]") {
  const Scenario sc = build_scenario(load_session(test::source_path("tests/data/linear_double_integrator.yaml")));
  Simulator sim(sc);
  const Trace& tr = sim.run();
  const Metrics m = compute_metrics(tr, sc.problem);
  const auto j = nlohmann::json::parse(metrics_to_json(m, tr, 0));
  CHECK(j["failed_solves"] == 0);
  const auto& plan = j["plan"];
  CHECK(plan["t"] == 0.0);
  CHECK(plan["dt"] == sc.problem.model.dt);
  CHECK(plan["state_names"] == std::vector<std::string>{"p", "v"});
  CHECK(plan["input_names"] == std::vector<std::string>{"u"});
  REQUIRE(plan["states"].size() == static_cast<std::size_t>(tr.horizon + 1));
  REQUIRE(plan["inputs"].size() == static_cast<std::size_t>(tr.horizon));
  for (int k = 0; k <= tr.horizon; ++k)
    for (int i = 0; i < tr.nx; ++i)
      CHECK(plan["states"][static_cast<std::size_t>(k)][static_cast<std::size_t>(i)].get<double>() ==
            tr.predicted_states(0)(i, k));
  CHECK(plan["inputs"][0][0].get<double>() == tr.u(0, 0));
  CHECK_FALSE(nlohmann::json::parse(metrics_to_json(m)).contains("plan"));
}
