// A start for a new robot: the text of a commented, runnable session (session_template.hpp).
#include "mpc/session/session_template.hpp"

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "mpc/common/error.hpp"

namespace mpc {

namespace {

/// Lines of YAML with their comments aligned in one column.
class Text {
 public:
  void line(std::string code, std::string comment = "") { lines_.push_back({std::move(code), std::move(comment)}); }
  void blank() { lines_.push_back({"", ""}); }
  /// A comment on its own line, indented like the code that follows.
  void note(const std::string& indent, const std::string& comment) { lines_.push_back({indent + "# " + comment, ""}); }
  std::string str() const {
    std::size_t column = 0;
    for (const auto& l : lines_)
      if (!l.comment.empty() && l.code.size() < 44) column = std::max(column, l.code.size());
    std::ostringstream o;
    for (const auto& l : lines_) {
      o << l.code;
      if (!l.comment.empty())
        o << std::string(std::max(column, l.code.size()) - l.code.size() + 2, ' ') << "# " << l.comment;
      o << "\n";
    }
    return o.str();
  }

 private:
  struct Line {
    std::string code, comment;
  };
  std::vector<Line> lines_;
};

std::string list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out + "]";
}

std::vector<std::string> repeat(const std::string& v, int n) {
  return std::vector<std::string>(static_cast<std::size_t>(n), v);
}

/// How the states split into chains (a run of states per chain) and which chain each input drives.
struct Chains {
  std::vector<int> start, length;  ///< per chain: first state, number of states
  std::vector<int> chain_of_input;
  int count() const { return static_cast<int>(start.size()); }
  /// The inputs that drive chain c (by name).
  std::vector<int> inputs_of(int c) const {
    std::vector<int> out;
    for (std::size_t j = 0; j < chain_of_input.size(); ++j)
      if (chain_of_input[j] == c) out.push_back(static_cast<int>(j));
    return out;
  }
};

/// `count` runs of states: `block` states each (the last one what is left), or with block 0 nx
/// split evenly (the first ones one longer). Input j drives chain j mod count.
Chains make_chains(int count, int nx, int nu, int block) {
  Chains ch;
  int s = 0;
  for (int c = 0; c < count; ++c) {
    const int len = block > 0 ? std::min(block, nx - s) : nx / count + (c < nx % count ? 1 : 0);
    ch.start.push_back(s);
    ch.length.push_back(len);
    s += len;
  }
  for (int j = 0; j < nu; ++j) ch.chain_of_input.push_back(j % count);
  return ch;
}

std::string input_name(int j) { return "u" + std::to_string(j + 1); }

/// "u1 + u3", or "" for none.
std::string input_sum(const std::vector<int>& inputs) {
  std::string out;
  for (int j : inputs) out += (out.empty() ? "" : " + ") + input_name(j);
  return out;
}

void check_size(int n, const char* what) {
  if (n < 1 || n > kTemplateMaxSize)
    throw InputError(what,
                     "expected 1 to " + std::to_string(kTemplateMaxSize) + " " + what + ", got " + std::to_string(n));
}

// -----------------------------------------------------------------------------------------
// [SECTION] The parts both templates share
// -----------------------------------------------------------------------------------------

void header(Text& t, TemplateKind kind, int nx, int nu) {
  const bool linear = kind == TemplateKind::linear;
  t.line(std::string("# A start for a new robot: ") +
         (linear ? "a linear model (chains of integrators)" : "a nonlinear model (damped pendulums)") + " with " +
         std::to_string(nx) + (nx == 1 ? " state" : " states") + " and " + std::to_string(nu) +
         (nu == 1 ? " input." : " inputs."));
  t.line(std::string("# Replace the ") + (linear ? "matrices" : "equations and parameters") +
         ", names and units (placeholders) with your robot's, then");
  t.line("#   mpcstudio-headless check this.yaml   (modes, controllability, sampling, reachable references)");
  t.line("#   mpcstudio-headless run this.yaml     (the closed loop, its metrics)");
  t.line("#   mpcstudio this.yaml                  (tune it with sliders)");
  t.line("version: 1", "session format version");
  t.line("name: My robot", "shown in reports, exports and the session store");
  t.line(std::string("description: ") + (linear ? "Chains of integrators" : "Damped pendulums") +
             " following a step on the first state.",
         "one line about the session");
}

/// model: with its kind and label.
void model_head(Text& t, TemplateKind kind) {
  const bool linear = kind == TemplateKind::linear;
  t.line("model:", linear ? "the robot: states, inputs and how they move"
                          : "the robot: states, inputs, parameters and equations");
  t.line(linear ? "  kind: linear" : "  kind: nonlinear",
         linear ? "matrices written here (kind: nonlinear: equations; name: <robot>: a shipped one)"
                : "equations written here (kind: linear: matrices; name: <robot>: a shipped one)");
  t.line("  name: my_robot", "the model's label in reports and exports");
}

/// model.states or model.inputs: {name, unit} per signal, with a note per signal (or none).
void signals(Text& t, const std::string& key, const std::string& comment, const std::vector<std::string>& names,
             const std::vector<std::string>& units, const std::vector<std::string>& notes) {
  t.line("  " + key + ":", comment);
  for (std::size_t i = 0; i < names.size(); ++i)
    t.line("    - {name: " + names[i] + ", unit: " + units[i] + "}", i < notes.size() ? notes[i] : "");
}

/// controller: weights (position-like states weighted 10, the others 1), bounds, solver.
/// The control period and horizon: longer chains of integrators are slower to settle and need a
/// longer look-ahead N dt for the unconstrained loop with these diagonal weights to stay stable.
struct Timing {
  std::string dt, horizon, look_ahead;
  std::string r = "0.1";  ///< input weight
};
Timing timing(int longest_chain) {
  if (longest_chain <= 3) return {"0.05", "25", "1.25"};
  if (longest_chain <= 6) return {"0.1", "40", "4"};
  if (longest_chain <= 12) return {"0.2", "60", "12"};
  return {"0.3", "60", "18"};
}

void controller(Text& t, const std::vector<std::string>& q, int nx, int nu, const Timing& tm,
                const std::string& u_bound, const std::string& input_unit) {
  std::vector<std::string> qn;
  for (const auto& v : q) qn.push_back(v == "0" ? "0" : v == "1" ? "10" : "100");  // 10 Q
  t.line("controller:", "the MPC: min Σ ‖q − r‖²_Q + ‖u − u_ref‖²_R + ‖q_N − r_N‖²_QN over N stages");
  t.line("  dt: " + tm.dt, "control period [s]: one MPC solve per period");
  t.line("  horizon: " + tm.horizon, "N: stages predicted (N dt = " + tm.look_ahead + " s ahead)");
  const bool untracked = std::find(q.begin(), q.end(), "0") != q.end();
  t.line("  Q: " + list(q), "stage state weights, one per state (or a full matrix as a list of rows)" +
                                std::string(untracked ? "; 0 = not tracked" : ""));
  t.line("  QN: " + list(qn),
         "terminal weight on the last predicted state (>= Q keeps short horizons stable; "
         "dare: the Riccati solution)");
  t.line("  R: " + list(repeat(tm.r, nu)),
         "input weights on u − u_ref, one per input: larger is gentler, and holds a rest that needs u ≠ u_ref "
         "further off");
  t.line("  bounds:", "hard limits; -.inf / .inf = none");
  t.line("    state_min: " + list(repeat("-.inf", nx)), "per state, on the predicted states q_1..q_N");
  t.line("    state_max: " + list(repeat(".inf", nx)));
  t.line("    input_min: " + list(repeat("-" + u_bound, nu)), "per input [" + input_unit + "]");
  t.line("    input_max: " + list(repeat(u_bound, nu)));
  t.line("  solver: {name: ipm}", "QP solver: admm | ipm | riccati | active-set (settings: {...} tunes it)");
}

void reference(Text& t, const std::string& state, const std::string& size, const std::string& unit,
               const std::string& inputs_note) {
  t.line("reference:", "what the states should follow (README \"Session files\" lists every kind)");
  t.line("  kind: step", "constant | sine | step | ramp | square | sawtooth | circle | csv | ...");
  t.line("  state: " + state, "the state it drives; the others follow base (zeros)");
  t.line("  size: " + size, "step height [" + unit + "]");
  t.line("  time: 1", "[s] when it steps");
  t.note("  ", inputs_note);
}

void simulation(Text& t, int nx, const std::string& plant, const std::string& plant_comment) {
  t.line("estimator:", "what the controller sees of the state");
  t.line("  kind: none", "none (the controller sees the true state) | kf | ekf | mhe (then measured: [...])");
  t.line("simulation:", "the closed-loop run");
  t.line("  duration: 10", "[s]");
  t.line("  plant: " + plant, plant_comment);
  t.line("  initial_state: " + list(repeat("0", nx)), "x(0), one per state");
  t.line("  seed: 1", "noise and disturbance seed: runs are reproducible bit for bit");
}

// -----------------------------------------------------------------------------------------
// [SECTION] Linear: chains of integrators
// -----------------------------------------------------------------------------------------

std::string linear_template(int nx, int nu) {
  const Chains ch = make_chains(std::min(nx, nu), nx, nu, 0);
  std::vector<std::string> names(static_cast<std::size_t>(nx)), units(names.size()), q(names.size());
  const char* letters[] = {"p", "v", "a", "j", "s"};
  for (int c = 0; c < ch.count(); ++c)
    for (int l = 0; l < ch.length[static_cast<std::size_t>(c)]; ++l) {
      const auto i = static_cast<std::size_t>(ch.start[static_cast<std::size_t>(c)] + l);
      names[i] = (l < 5 ? std::string(letters[l]) : "d" + std::to_string(l) + "_") + std::to_string(c + 1);
      units[i] = l == 0 ? "m" : l == 1 ? "m/s" : "m/s^" + std::to_string(l);
      q[i] = l == 0 ? "10" : "1";
    }
  std::vector<std::string> input_units;
  for (int j = 0; j < nu; ++j) {
    const int len = ch.length[static_cast<std::size_t>(ch.chain_of_input[static_cast<std::size_t>(j)])];
    input_units.push_back(len == 1 ? "m/s" : "m/s^" + std::to_string(len));
  }

  Text t;
  header(t, TemplateKind::linear, nx, nu);
  model_head(t, TemplateKind::linear);
  t.line("  time: continuous", "x' = A x + B u + c (discrete: x[k+1] = A x[k] + B u[k] + c, then dt: <s>)");
  t.line("  discretization: zoh", "how the MPC samples it at controller.dt: zoh | euler | tustin | foh");
  signals(t, "states", "one per row of A: name and unit (placeholders)", names, units, {});
  std::vector<std::string> inputs;
  for (int j = 0; j < nu; ++j) inputs.push_back(input_name(j));
  signals(t, "inputs", "one per column of B", inputs, input_units, {});
  // A and B rows, each with the equation it writes.
  std::vector<std::vector<std::string>> A(static_cast<std::size_t>(nx), repeat("0", nx)), B(A.size(), repeat("0", nu));
  std::vector<std::string> rhs(A.size());
  for (int c = 0; c < ch.count(); ++c) {
    const int s = ch.start[static_cast<std::size_t>(c)], len = ch.length[static_cast<std::size_t>(c)];
    for (int l = 0; l + 1 < len; ++l) {
      A[static_cast<std::size_t>(s + l)][static_cast<std::size_t>(s + l + 1)] = "1";
      rhs[static_cast<std::size_t>(s + l)] = names[static_cast<std::size_t>(s + l + 1)];
    }
    const auto last = static_cast<std::size_t>(s + len - 1);
    for (int j : ch.inputs_of(c)) B[last][static_cast<std::size_t>(j)] = "1";
    rhs[last] = input_sum(ch.inputs_of(c));
  }
  t.line("  A:", "nx x nx, one row per state: the row of x_i' (here a chain: each state's rate is the next state)");
  for (int i = 0; i < nx; ++i)
    t.line("    - " + list(A[static_cast<std::size_t>(i)]),
           names[static_cast<std::size_t>(i)] + "' = " + rhs[static_cast<std::size_t>(i)]);
  t.line("  B:", "nx x nu: how each input enters each state's rate");
  for (int i = 0; i < nx; ++i) t.line("    - " + list(B[static_cast<std::size_t>(i)]));
  t.line("  c: " + list(repeat("0", nx)), "affine term, nx (optional: a constant drift such as gravity)");
  t.line("  operating_point:", "the rest point the model is written about (optional, zeros)");
  t.line("    state: " + list(repeat("0", nx)));
  t.line("    input: " + list(repeat("0", nu)), "also the default input reference u_ref");
  controller(t, q, nx, nu, timing(*std::max_element(ch.length.begin(), ch.length.end())), "5", "input units");
  reference(t, names[0], "1", units[0], "inputs: {u1: 0.5}   u_ref per input (default: the operating input)");
  simulation(t, nx, "linear", "linear: the sampled model steps | nonlinear: x' = A x + B u + c integrated (RK4)");
  return t.str();
}

// -----------------------------------------------------------------------------------------
// [SECTION] Nonlinear: damped pendulums
// -----------------------------------------------------------------------------------------

std::string nonlinear_template(int nx, int nu) {
  const int pendulums = nx / 2;
  const bool mass = nx % 2 == 1;
  const Chains ch = make_chains(pendulums + (mass ? 1 : 0), nx, nu, 2);  // the mass is the last "chain" of 1
  std::vector<std::string> names, units, q;
  for (int i = 0; i < pendulums; ++i) {
    names.push_back("theta" + std::to_string(i + 1));
    units.push_back("rad");
    // A pendulum without a torque of its own hangs where its springs hold it: its angle is not
    // weighted, so the reference on theta1 stays a rest point the MPC can reach.
    q.push_back(ch.inputs_of(i).empty() ? "0" : "10");
    names.push_back("omega" + std::to_string(i + 1));
    units.push_back("rad/s");
    q.push_back("1");
  }
  if (mass) {
    names.push_back("v");
    units.push_back("m/s");
    q.push_back("10");
  }

  Text t;
  header(t, TemplateKind::nonlinear, nx, nu);
  model_head(t, TemplateKind::nonlinear);
  t.line("  discretization: zoh", "how the MPC samples the linearization at controller.dt: zoh | euler | tustin | foh");
  signals(t, "states", "name and unit (placeholders); each has an equation under dynamics", names, units, {});
  std::vector<std::string> inputs, input_units, input_notes;
  for (int j = 0; j < nu; ++j) {
    const int c = ch.chain_of_input[static_cast<std::size_t>(j)];
    const bool on_mass = mass && c == pendulums;
    inputs.push_back(input_name(j));
    input_units.push_back(on_mass ? "N" : "N*m");
    input_notes.push_back(on_mass ? "force on the mass" : "torque on pendulum " + std::to_string(c + 1));
  }
  signals(t, "inputs", "the names the equations use", inputs, input_units, input_notes);
  t.line("  parameters:", "name: value, or {value, unit, description}; model.parameters.<name> in sweeps");
  if (pendulums > 0) {
    t.line("    m: {value: 1, unit: kg, description: pendulum mass}");
    t.line("    l: {value: 0.5, unit: m, description: pendulum length}");
    t.line("    g: {value: 9.81, unit: m/s^2, description: gravity}");
    t.line("    b: {value: 0.1, unit: N*m*s/rad, description: joint damping}");
  }
  if (pendulums > 1) t.line("    k: {value: 1, unit: N*m/rad, description: spring between neighbouring pendulums}");
  if (mass) {
    t.line("    M: {value: 1, unit: kg, description: mass}");
    t.line(std::string("    d: {value: 0.5, unit: N*s/m, description: ") +
           (pendulums > 0 ? "damper between the last pendulum's tip and the mass}" : "viscous damping}"));
  }
  t.line("  dynamics:",
         "each state's time derivative: + - * / ^, sin, cos, exp, sqrt, ..., states, inputs, parameters");
  for (int i = 0; i < pendulums; ++i) {
    const std::string th = names[static_cast<std::size_t>(2 * i)], om = names[static_cast<std::size_t>(2 * i + 1)];
    std::string torque = "-b*" + om;
    if (i > 0) torque += " + k*(" + names[static_cast<std::size_t>(2 * i - 2)] + " - " + th + ")";
    if (i + 1 < pendulums) torque += " + k*(" + names[static_cast<std::size_t>(2 * i + 2)] + " - " + th + ")";
    if (mass && i + 1 == pendulums) torque += " - l*d*(l*" + om + " - v)";
    const std::string u = input_sum(ch.inputs_of(i));
    if (!u.empty()) torque += " + " + u;
    t.line("    " + th + ": \"" + om + "\"", "angle from hanging down");
    t.line("    " + om + ": \"-g/l*sin(" + th + ") + (" + torque + ")/(m*l^2)\"",
           i == 0 ? "gravity, damping" + std::string(pendulums > 1 ? ", springs" : "") + (u.empty() ? "" : ", torque")
                  : "");
  }
  if (mass) {
    const std::string u = input_sum(ch.inputs_of(pendulums));
    const std::string om = pendulums > 0 ? names[static_cast<std::size_t>(2 * pendulums - 1)] : "";
    std::string rhs = pendulums > 0 ? "d*(l*" + om + " - v)" : "-d*v";
    rhs = u.empty() ? rhs + "/M" : "(" + rhs + " + " + u + ")/M";
    t.line("    v: \"" + rhs + "\"", pendulums > 0 ? "dragged by the damper" : "damped, pushed by the force");
  }
  t.line("  operating_point:", "where the MPC linearizes the equations: at rest, hanging down");
  t.line("    state: " + list(repeat("0", nx)));
  t.line("    input: " + list(repeat("0", nu)), "also the default input reference u_ref");
  t.note("    ", "trim: {inputs: [u1]}   solves those inputs so the state holds still there (e.g. a tilted rest)");
  Timing tm = timing(2);
  tm.r = "0.01";
  controller(t, q, nx, nu, tm, "5", "N*m or N, as declared");
  reference(t, names[0], "0.5", units[0],
            "inputs: {u1: 2.5}   u_ref per input (default: the operating input, 0): the input that holds the step "
            "lets R be larger without an offset");
  simulation(t, nx, "nonlinear", "nonlinear: the equations integrated (RK4) | linear: the sampled linearization");
  return t.str();
}

}  // namespace

std::string session_template(TemplateKind kind, int nx, int nu) {
  check_size(nx, "states");
  check_size(nu, "inputs");
  return kind == TemplateKind::linear ? linear_template(nx, nu) : nonlinear_template(nx, nu);
}

}  // namespace mpc
