// Session values by key path: set-then-get round trips, set values reaching the built
// scenario, the keys listed for a session, and errors that name the key.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"
#include "mpc/common/io.hpp"
#include "mpc/session/build_scenario.hpp"
#include "mpc/session/session.hpp"
#include "mpc/session/session_keys.hpp"
#include "test_helpers.hpp"

using namespace mpc;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

Session tumbller() { return load_session(test::source_path("sessions/tumbller_sine.yaml")); }

/// The InputError `f` throws (fails the test when it throws none).
template <typename F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no InputError thrown");
  return InputError("", "");
}

const SessionKey* find_key(const std::vector<SessionKey>& keys, const std::string& path) {
  for (const SessionKey& k : keys)
    if (k.path == path) return &k;
  return nullptr;
}

}  // namespace

TEST_CASE("key paths are split into keys and indices", "[session][keys]") {
  const std::vector<KeyStep> steps = parse_key_path("controller.Q[1][2]");
  REQUIRE(steps.size() == 4);
  CHECK(steps[0].key == "controller");
  CHECK(steps[1].key == "Q");
  CHECK(steps[2].key.empty());
  CHECK(steps[2].index == 1);
  CHECK(steps[3].index == 2);
  CHECK(parse_key_path("model.parameters.cart_mass").size() == 3);
  for (const char* bad : {"", "controller..Q", "controller.Q[", "controller.Q[x]", "controller.Q[-1]",
                          "controller.Q[0]x", "controller."}) {
    const InputError e = error_of([&] { parse_key_path(bad); });
    CHECK(e.where() == bad);
    CHECK_THAT(e.what(), Contains("bad key path"));
  }
  CHECK(error_of([] { parse_key_path("a..b", "--param"); }).where() == "--param");
}

TEST_CASE("a value set by key path reads back the same", "[session][keys]") {
  const std::vector<std::pair<std::string, std::string>> values = {
      {"controller.horizon", "25"},
      {"controller.dt", "0.02"},
      {"controller.Q[0]", "500"},
      {"controller.R[0]", "0.5"},
      {"controller.bounds.state_max[1]", "0.5"},
      {"controller.bounds.state_min[0]", "-.inf"},
      {"controller.solver.settings.rho", "0.2"},
      {"controller.solver.settings.max_iter", "100"},
      {"controller.solver.settings.polish", "false"},
      {"controller.fallback.kind", "pd"},
      {"controller.decoupled", "false"},
      {"model.parameters.cart_mass", "0.6"},
      {"reference.amplitude", "0.4"},
      {"reference.phase", "0.1"},
      {"simulation.duration", "2"},
      {"simulation.seed", "7"},
      {"simulation.initial_state[2]", "0.05"},
      {"estimator.kind", "kf"},
      {"estimator.horizon", "12"},
      {"description", "\"x: y # not a comment\""},
      {"controller.QN", "[1, 2, 3, 4]"},
  };
  for (const auto& [path, value] : values) {
    INFO(path << " = " << value);
    Session s = tumbller();
    set_session_value(s, path, value);
    CHECK(get_session_value(s, path) == value);
  }
  Session s = tumbller();
  set_session_value(s, "description", "\"x: y # not a comment\"");
  CHECK(s.description == "x: y # not a comment");
  set_session_value(s, "controller.Q[1][1]", "0.2");  // a diagonal weight by row and column
  CHECK(s.controller.Q(1, 1) == 0.2);
  CHECK(get_session_value(s, "controller.Q[1]") == "0.2");
  CHECK(get_session_value(s, "controller.Q[1][1]") == "0.2");
  CHECK(get_session_value(s, "controller.Q[0][1]") == "0");
  CHECK(get_session_value(s, "controller.Q") == "[1000, 0.2, 3, 0.1]");
  CHECK(get_session_value(s, "model.parameters.cart_mass").empty());  // the model's default
}

TEST_CASE("every listed key of every shipped session can be set to its own value", "[session][keys]") {
  for (const char* file : {"sessions/tumbller_sine.yaml", "sessions/ballbot_step.yaml", "sessions/drone_step.yaml",
                           "sessions/tumbller_replay.yaml"}) {
    const Session s = load_session(test::source_path(file));
    const std::string yaml = session_to_yaml(s);
    const std::vector<SessionKey> keys = session_keys(s);
    REQUIRE_FALSE(keys.empty());
    for (const SessionKey& k : keys) {
      INFO(file << ": " << k.path << " = " << k.value);
      CHECK(get_session_value(s, k.path) == k.value);
      if (k.value.empty()) continue;
      Session copy = s;
      set_session_value(copy, k.path, k.value);
      CHECK(session_to_yaml(copy) == yaml);
    }
  }
}

TEST_CASE("the keys of a session list its model's parameters, solver settings and reference parameters",
          "[session][keys]") {
  const std::vector<SessionKey> keys = session_keys(tumbller());
  const auto value = [&](const std::string& path) {
    const SessionKey* k = find_key(keys, path);
    REQUIRE(k != nullptr);
    return k->value;
  };
  CHECK(keys.front().path == "version");
  CHECK(value("controller.horizon") == "20");
  CHECK(value("controller.Q[0]") == "1000");
  CHECK(value("controller.bounds.state_max[0]") == ".inf");
  CHECK(value("controller.solver.name") == "admm");
  CHECK(value("controller.solver.settings.eps_abs") == "0.0001");
  CHECK(value("controller.solver.settings.rho") == "0.1");
  CHECK(value("controller.fallback.kind") == "hold");  // written only when not the default, listed always
  CHECK(value("model.parameters.cart_mass").empty());  // the model's default
  CHECK(value("reference.kind") == "sine");
  CHECK(value("reference.state") == "x");
  CHECK(value("reference.amplitude") == "0.3");
  CHECK(value("reference.phase").empty());  // optional parameter of the sine
  CHECK(value("estimator.process_noise").empty());
  CHECK(value("simulation.duration") == "10");
  CHECK(find_key(keys, "reference.file") == nullptr);    // only the csv kind reads a file
  CHECK(find_key(keys, "reference.states") == nullptr);  // a sine drives one state
  CHECK(find_key(keys, "controller.Q") == nullptr);      // listed per entry

  const Session step = load_session(test::source_path("sessions/ballbot_step.yaml"));
  const std::vector<SessionKey> ballbot = session_keys(step);
  const SessionKey* size = find_key(ballbot, "reference.size");
  REQUIRE(size != nullptr);
  CHECK(std::stod(size->value) == step.reference.params.at("size"));           // 2 m of ball travel in rad
  CHECK(find_key(ballbot, "controller.solver.settings.max_iter") != nullptr);  // active-set's own settings
}

TEST_CASE("a value set by key path changes the built scenario", "[session][keys]") {
  Session s = tumbller();
  const Scenario before = build_scenario(s);
  set_session_value(s, "controller.Q[0]", "250");
  set_session_value(s, "controller.horizon", "30");
  set_session_value(s, "controller.bounds.state_max[1]", "0.25");
  set_session_value(s, "model.parameters.cart_mass", "0.8");
  const Scenario after = build_scenario(s);
  CHECK(before.problem.Q(0, 0) == 1000);
  CHECK(after.problem.Q(0, 0) == 250);
  CHECK(after.problem.horizon == 30);
  CHECK(after.problem.x_max(1) == 0.25);
  CHECK(after.parameters.get("cart_mass") == 0.8);
  CHECK_FALSE(after.problem.model.B.isApprox(before.problem.model.B));

  // An off-diagonal weight is set with its mirror: the weight stays symmetric and is written as rows.
  set_session_value(s, "controller.Q[0][2]", "5");
  CHECK(s.controller.Q(0, 2) == 5);
  CHECK(s.controller.Q(2, 0) == 5);
  CHECK(build_scenario(s).problem.Q(2, 0) == 5);
  CHECK(get_session_value(s, "controller.Q[2][0]") == "5");
  CHECK_THAT(session_to_yaml(s), Contains("  Q:\n    - [250, 0, 5, 0]\n"));
}

TEST_CASE("a key path set on a session keeps the rest of the session", "[session][keys]") {
  Session s = tumbller();
  s.source_dir = "some/dir";
  set_session_value(s, "controller.solver.settings.rho", "0.3");
  set_session_value(s, "controller.solver.name", "ipm");  // ipm with the settings the session holds for it
  CHECK(s.controller.solver.name == "ipm");
  CHECK(s.controller.solver.admm.rho == 0.3);
  CHECK(s.controller.solver.ipm.eps_abs == IpmSettings{}.eps_abs);
  set_session_value(s, "controller.solver.settings.max_iter", "50");
  CHECK(s.controller.solver.ipm.max_iter == 50);
  set_session_value(s, "controller.solver.name", "admm");
  CHECK(s.controller.solver.admm.rho == 0.3);
  CHECK(s.source_dir == "some/dir");

  set_session_value(s, "controller.bounds.input_max", "");  // an empty value removes the key
  CHECK(s.controller.input_max.empty());
  CHECK(get_session_value(s, "controller.bounds.input_max").empty());
}

TEST_CASE("a session file edited by key path keeps its own text", "[session][keys]") {
  const std::string path = test::source_path("sessions/tumbller_sine.yaml");
  SessionEditor editor(read_file(path), path);
  // The file's settings (eps_abs, eps_rel, max_iter) are written for whichever solver it names.
  editor.set("controller.solver.name", "ipm");
  SessionEditor copy = editor;
  copy.set("controller.horizon", "15");
  const Session s = editor.session();
  CHECK(s.controller.solver.name == "ipm");
  CHECK(s.controller.solver.ipm.eps_abs == 1e-4);
  CHECK(s.controller.solver.ipm.max_iter == 4000);
  CHECK(s.controller.horizon == 20);  // the copy is a separate tree
  CHECK(copy.session().controller.horizon == 15);

  // Values that only fit together: a new model with weights of its size.
  SessionEditor model(tumbller());
  model.set("model.name", "ballbot");
  model.set("controller.Q", "[1, 1, 1, 1]");
  model.set("controller.QN", "[1, 1, 1, 1]");
  model.set("controller.R", "[1, 1, 1, 1]");
  model.set("controller.bounds", "");
  model.set("simulation.initial_state", "");
  model.set("reference.state", "theta");
  const Session ballbot = model.session();
  CHECK(ballbot.model == "ballbot");
  CHECK(ballbot.controller.R.rows() == 4);

  const InputError e = error_of([&] { SessionEditor("controller: [", "x.yaml"); });
  CHECK(e.where() == "x.yaml");
  CHECK_THAT(e.what(), Contains("YAML syntax error"));
  CHECK(error_of([&] { SessionEditor("- 1", "x.yaml"); }).where() == "x.yaml");
}

TEST_CASE("bad keys, indices and values are errors that name the key", "[session][keys]") {
  const Session original = tumbller();
  const std::string yaml = session_to_yaml(original);
  struct Case {
    std::string path, value, where, message;
  };
  const std::vector<Case> cases = {
      {"controller.horzon", "1", "controller.horzon", "unknown key; expected one of dt, horizon, Q, QN, R, bounds"},
      {"simulaton.duration", "1", "simulaton", "unknown key; expected one of version, name, description, model"},
      {"model.parameters.cart_mas", "1", "model.parameters.cart_mas", "expected one of cart_mass"},
      {"controller.solver.settings.rhoo", "1", "controller.solver.settings.rhoo", "expected one of rho, sigma"},
      {"reference.amplitud", "1", "reference.amplitud", "not a parameter of kind 'sine'; expected: amplitude"},
      {"controller.Q[7]", "1", "controller.Q[7]", "index out of range: controller.Q has 4 entries"},
      {"controller.Q[0][7]", "1", "controller.Q[0][7]", "index out of range: controller.Q[0] has 4 entries"},
      {"estimator.process_noise[0]", "1", "estimator.process_noise[0]", "estimator.process_noise is not set"},
      {"controller.horizon", "abc", "controller.horizon", "expected an integer, got 'abc'"},
      {"controller.horizon", "1.5", "controller.horizon", "expected an integer, got '1.5'"},
      {"controller.horizon", "0", "controller.horizon", "expected an integer >= 1"},
      {"controller.dt", "fast", "controller.dt", "expected a number, got 'fast'"},
      {"controller.decoupled", "0", "controller.decoupled", "expected true or false"},
      {"controller.Q", "1", "controller.Q", "is a list of 4; set one entry (controller.Q[0])"},
      {"controller.bounds", "1", "controller.bounds", "is a mapping (state_min, state_max, input_min, input_max)"},
      {"controller.Q.x", "1", "controller.Q", "is a list; index it (controller.Q[0]) instead of .x"},
      {"name.x", "1", "name", "is a value ('Tumbller sine tracking'), it has no key 'x'"},
      {"controller.Q[0]", "[1, 2", "controller.Q[0]", "value is not valid YAML"},
      {"controller.solver.name", "osqp", "controller.solver.name", "unknown solver 'osqp'"},
      {"controller..Q", "1", "controller..Q", "bad key path"},
  };
  for (const Case& c : cases) {
    INFO(c.path << " = " << c.value);
    Session s = original;
    const InputError e = error_of([&] { set_session_value(s, c.path, c.value); });
    CHECK(e.where() == c.where);
    CHECK_THAT(e.what(), StartsWith(c.where + ": "));
    CHECK_THAT(e.what(), Contains(c.message));
    CHECK(session_to_yaml(s) == yaml);  // unchanged
  }

  const std::vector<Case> get_cases = {
      {"controller.horzon", "", "controller.horzon", "unknown key; expected one of dt, horizon, Q"},
      {"reference.amplitud", "", "reference.amplitud",
       "expected one of kind, state, states, file, base, inputs, amplitude"},
      {"controller.Q[4]", "", "controller.Q[4]", "index out of range: controller.Q has 4 entries"},
      {"controller.bounds", "", "controller.bounds", "is a mapping; get one of its keys (state_min, state_max"},
      {"controller.horizon.x", "", "controller.horizon", "is a value ('20'), it has no key 'x'"},
      {"controller.Q[0][1][2]", "", "controller.Q[0][1]", "is not a list (controller.Q[0] is '1000')"},
  };
  for (const Case& c : get_cases) {
    INFO(c.path);
    const InputError e = error_of([&] { get_session_value(original, c.path); });
    CHECK(e.where() == c.where);
    CHECK_THAT(e.what(), Contains(c.message));
  }
}
