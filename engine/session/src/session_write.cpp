// Writing session files: a Session as canonical YAML text that parse_session reads back to an
// equal Session.
#include <filesystem>
#include <sstream>

#include "mpc/common/io.hpp"
#include "mpc/session/session.hpp"
#include "session_yaml.hpp"

namespace mpc {

using namespace session_yaml;

namespace {

/// Row i of a matrix.
std::vector<double> matrix_row(const Eigen::MatrixXd& m, Eigen::Index i) {
  std::vector<double> row(static_cast<std::size_t>(m.cols()));
  for (Eigen::Index j = 0; j < m.cols(); ++j) row[static_cast<std::size_t>(j)] = m(i, j);
  return row;
}

/// Diagonal weights as one list, anything else as rows.
void write_weight(std::ostringstream& out, const char* key, const Eigen::MatrixXd& w) {
  const bool square = w.rows() == w.cols();
  bool diagonal = square;
  for (Eigen::Index i = 0; diagonal && i < w.rows(); ++i) {
    for (Eigen::Index j = 0; diagonal && j < w.cols(); ++j) diagonal = i == j || w(i, j) == 0.0;
  }
  if (diagonal) {
    std::vector<double> d(static_cast<std::size_t>(w.rows()));
    for (Eigen::Index i = 0; i < w.rows(); ++i) d[static_cast<std::size_t>(i)] = w(i, i);
    out << "  " << key << ": " << format_list(d) << "\n";
    return;
  }
  out << "  " << key << ":\n";
  for (Eigen::Index i = 0; i < w.rows(); ++i) out << "    - " << format_list(matrix_row(w, i)) << "\n";
}

void write_solver(std::ostringstream& out, const SolverConfig& solver) {
  out << "  solver:\n";
  out << "    name: " << format_string(solver.name) << "\n";
  const std::vector<SettingInfo> settings = solver_settings(solver);
  if (!settings.empty()) out << "    settings:\n";
  for (const auto& info : settings) out << "      " << info.name << ": " << format_setting(info) << "\n";
}

// Keys added after the first session files are written only when they differ from their
// defaults (or with `every_key`), so older files stay as they are and the text is still a
// fixed point.

void write_controller(std::ostringstream& out, const ControllerConfig& c, bool every_key) {
  out << "controller:\n";
  out << "  dt: " << format_number(c.dt) << "\n";
  out << "  horizon: " << c.horizon << "\n";
  write_weight(out, "Q", c.Q);
  if (c.QN_dare)
    out << "  QN: dare\n";
  else
    write_weight(out, "QN", c.QN);
  write_weight(out, "R", c.R);
  if (!c.state_min.empty() || !c.state_max.empty() || !c.input_min.empty() || !c.input_max.empty()) {
    out << "  bounds:\n";
    const auto bound = [&](const char* key, const std::vector<double>& v) {
      if (!v.empty()) out << "    " << key << ": " << format_list(v) << "\n";
    };
    bound("state_min", c.state_min);
    bound("state_max", c.state_max);
    bound("input_min", c.input_min);
    bound("input_max", c.input_max);
  }
  write_solver(out, c.solver);
  if (every_key || c.fallback.kind != FallbackConfig{}.kind || c.fallback.gain.size() > 0) {
    out << "  fallback:\n";
    out << "    kind: " << format_string(c.fallback.kind) << "\n";
    if (c.fallback.gain.size() > 0) {
      out << "    gain:\n";
      for (Eigen::Index i = 0; i < c.fallback.gain.rows(); ++i) {
        out << "      - " << format_list(matrix_row(c.fallback.gain, i)) << "\n";
      }
    }
  }
  if (every_key || c.decoupled) out << "  decoupled: " << (c.decoupled ? "true" : "false") << "\n";
}

void write_reference(std::ostringstream& out, const ReferenceConfig& r) {
  out << "reference:\n";
  out << "  kind: " << format_string(r.kind) << "\n";
  if (!r.state.empty()) out << "  state: " << format_string(r.state) << "\n";
  if (!r.states.empty()) out << "  states: " << format_names(r.states) << "\n";
  if (!r.file.empty()) out << "  file: " << format_string(r.file) << "\n";
  if (!r.base.empty()) out << "  base: " << format_list(r.base) << "\n";
  for (const auto& [key, value] : r.params) out << "  " << format_string(key) << ": " << format_number(value) << "\n";
  if (r.inputs.empty()) return;
  out << "  inputs:\n";
  for (const InputReference& in : r.inputs) {
    out << "    " << format_string(in.input) << ": ";
    if (in.constant) {
      out << format_number(in.value) << "\n";
      continue;
    }
    const ReferenceConfig& g = in.signal;
    out << "{kind: " << format_string(g.kind);
    if (!g.state.empty()) out << ", state: " << format_string(g.state);
    if (!g.file.empty()) out << ", file: " << format_string(g.file);
    for (const auto& [key, value] : g.params) out << ", " << format_string(key) << ": " << format_number(value);
    out << "}\n";
  }
}

void write_estimator(std::ostringstream& out, const EstimatorConfig& e, bool every_key) {
  const EstimatorConfig e0{};
  out << "estimator:\n  kind: " << format_string(e.kind) << "\n";
  if (!e.measured.empty()) out << "  measured: " << format_names(e.measured) << "\n";
  if (!e.measurement_noise.empty()) out << "  measurement_noise: " << format_list(e.measurement_noise) << "\n";
  if (!e.process_noise.empty()) out << "  process_noise: " << format_list(e.process_noise) << "\n";
  if (!e.initial_std.empty()) out << "  initial_std: " << format_list(e.initial_std) << "\n";
  if (!e.initial_error.empty()) out << "  initial_error: " << format_list(e.initial_error) << "\n";
  if (every_key || e.horizon != e0.horizon) out << "  horizon: " << e.horizon << "\n";
  if (every_key || e.gate_probability != e0.gate_probability) {
    out << "  gate_probability: " << format_number(e.gate_probability) << "\n";
  }
  if (every_key || e.log.time != e0.log.time || !e.log.measurement.empty() || !e.log.input.empty()) {
    out << "  log:\n";
    out << "    time: " << format_string(e.log.time) << "\n";
    if (!e.log.measurement.empty()) out << "    measurement: " << format_names(e.log.measurement) << "\n";
    if (!e.log.input.empty()) out << "    input: " << format_names(e.log.input) << "\n";
  }
}

void write_simulation(std::ostringstream& out, const SimulationConfig& sim, bool every_key) {
  const SimulationConfig sim0{};
  out << "simulation:\n";
  out << "  duration: " << format_number(sim.duration) << "\n";
  out << "  plant: " << format_string(sim.plant) << "\n";
  if (!sim.initial_state.empty()) out << "  initial_state: " << format_list(sim.initial_state) << "\n";
  out << "  seed: " << sim.seed << "\n";
  if (every_key || sim.substeps != sim0.substeps) out << "  substeps: " << sim.substeps << "\n";
  if (every_key || sim.inner_loop != sim0.inner_loop) {
    out << "  inner_loop: " << (sim.inner_loop ? "true" : "false") << "\n";
  }
  const DisturbanceConfig& d = sim.disturbance;
  if (!d.input_offset.empty() || !d.input_std.empty() || !d.state_std.empty()) {
    out << "  disturbance:\n";
    if (!d.input_offset.empty()) out << "    input_offset: " << format_list(d.input_offset) << "\n";
    if (!d.input_std.empty()) out << "    input_std: " << format_list(d.input_std) << "\n";
    if (!d.state_std.empty()) out << "    state_std: " << format_list(d.state_std) << "\n";
  }
}

}  // namespace

std::string session_yaml::write_session(const Session& s, bool every_key) {
  std::ostringstream out;
  out << "version: " << s.version << "\n";
  if (!s.name.empty()) out << "name: " << format_string(s.name) << "\n";
  if (!s.description.empty()) out << "description: " << format_string(s.description) << "\n";
  write_model_section(out, s);
  write_controller(out, s.controller, every_key);
  write_reference(out, s.reference);
  write_estimator(out, s.estimator, every_key);
  write_simulation(out, s.simulation, every_key);
  return out.str();
}

std::string session_to_yaml(const Session& s) { return write_session(s, false); }

namespace {

/// `file` (relative to `from`) as a path relative to `to`; absolute paths and "" stay as they are.
std::string rebased(const std::string& file, const std::string& from, const std::string& to) {
  namespace fs = std::filesystem;
  if (file.empty() || fs::path(file).is_absolute()) return file;
  std::error_code ec;
  const fs::path target = fs::absolute(fs::path(from.empty() ? "." : from) / file, ec);
  const fs::path dir = fs::absolute(to.empty() ? "." : to, ec);
  const fs::path rel = target.lexically_normal().lexically_relative(dir.lexically_normal());
  return ec || rel.empty() ? target.lexically_normal().string() : rel.string();
}

/// The session with every relative file it names (model matrices, the reference's CSV files)
/// pointing at the same files from the folder `to`.
Session with_paths_from(Session s, const std::string& to) {
  const std::string& from = s.source_dir;
  LinearModelSpec& m = s.linear_model;
  m.file = rebased(m.file, from, to);
  for (MatrixSource* x : {&m.A, &m.B, &m.c, &m.C, &m.D})
    if (x->origin != MatrixSource::Origin::absent) x->file = rebased(x->file, from, to);
  s.reference.file = rebased(s.reference.file, from, to);
  for (InputReference& in : s.reference.inputs) in.signal.file = rebased(in.signal.file, from, to);
  s.source_dir = to;
  return s;
}

}  // namespace

void save_session(const Session& s, const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  write_file_atomic(path, session_to_yaml(with_paths_from(s, dir)));
}

}  // namespace mpc
