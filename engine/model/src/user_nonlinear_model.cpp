// Nonlinear models given as equations in a session (see user_model.hpp): compiled once by
// CompiledModelEquations, linearized at the operating point with exact Jacobians.
#include <cmath>
#include <cstdio>

#include "mpc/common/error.hpp"
#include "mpc/model/expression.hpp"
#include "mpc/model/user_model.hpp"
#include "user_model_common.hpp"

namespace mpc {
namespace {

int index_of(const std::vector<std::string>& names, const std::string& name, const std::string& where,
             const char* what) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InputError(where, "'" + name + "' is not " + what + "; expected one of " + known);
}

std::string point_text(const std::vector<std::string>& names, const Eigen::VectorXd& v) {
  std::string out;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s = %g", names[static_cast<std::size_t>(i)].c_str(), v(i));
    out += (out.empty() ? "" : ", ") + std::string(buf);
  }
  return out;
}

struct Equations {
  std::shared_ptr<const CompiledModelEquations> compiled;
  std::vector<std::string> states, inputs, parameters;
  std::vector<std::string> dynamics_keys;  ///< "model.dynamics.<state>"
};

Equations compile(const NonlinearModelSpec& spec) {
  Equations e;
  const int nx = static_cast<int>(spec.states.size()), nu = static_cast<int>(spec.inputs.size());
  if (nx == 0) throw InputError("model.states", "missing; list the state names, e.g. [x, x_dot]");
  if (nu == 0) throw InputError("model.inputs", "missing; list the input names, e.g. [F]");
  e.states = user_model_detail::names_or_numbered(signal_names(spec.states), nx, "x", "model.states", "state");
  e.inputs = user_model_detail::names_or_numbered(signal_names(spec.inputs), nu, "u", "model.inputs", "input");
  for (const Parameter& p : spec.parameters) e.parameters.push_back(p.name);
  if (static_cast<int>(spec.dynamics.size()) != nx) {
    throw InputError("model.dynamics", "expected one equation per state (" + std::to_string(nx) + "), got " +
                                           std::to_string(spec.dynamics.size()));
  }
  std::vector<EquationText> f, g;
  for (int i = 0; i < nx; ++i) {
    e.dynamics_keys.push_back("model.dynamics." + e.states[static_cast<std::size_t>(i)]);
    f.push_back({e.dynamics_keys.back(), spec.dynamics[static_cast<std::size_t>(i)]});
  }
  for (const OutputEquation& o : spec.outputs) g.push_back({"model.outputs." + o.signal.name, o.equation});
  e.compiled = std::make_shared<const CompiledModelEquations>(ExpressionScope{e.states, e.inputs, e.parameters}, f, g);
  return e;
}

/// u_op with the trim inputs solved (Gauss–Newton on the exact B) so that the trim states'
/// derivatives vanish at x_op.
Eigen::VectorXd trimmed_input(const Equations& e, const OperatingPointSpec& op, const Eigen::VectorXd& x,
                              Eigen::VectorXd u, const Eigen::VectorXd& p) {
  if (op.trim_inputs.empty()) {
    if (!op.trim_states.empty())
      throw InputError("model.operating_point.trim.inputs",
                       "missing; name the inputs to solve for (trim.states lists the derivatives they zero)");
    return u;
  }
  std::vector<int> iu, ix;
  for (std::size_t k = 0; k < op.trim_inputs.size(); ++k)
    iu.push_back(index_of(e.inputs, op.trim_inputs[k], "model.operating_point.trim.inputs[" + std::to_string(k) + "]",
                          "an input"));
  if (op.trim_states.empty())
    for (std::size_t i = 0; i < e.states.size(); ++i) ix.push_back(static_cast<int>(i));
  for (std::size_t k = 0; k < op.trim_states.size(); ++k)
    ix.push_back(index_of(e.states, op.trim_states[k], "model.operating_point.trim.states[" + std::to_string(k) + "]",
                          "a state"));
  const int nx = static_cast<int>(x.size()), nu = static_cast<int>(u.size());
  Eigen::VectorXd f(nx);
  Eigen::MatrixXd A(nx, nx), B(nx, nu);
  Eigen::VectorXd r(static_cast<Eigen::Index>(ix.size()));
  Eigen::MatrixXd J(static_cast<Eigen::Index>(ix.size()), static_cast<Eigen::Index>(iu.size()));
  double norm = 0.0;
  for (int it = 0; it < 50; ++it) {
    e.compiled->dynamics(x, u, p, f);
    e.compiled->jacobians(x, u, p, A, B);
    for (std::size_t a = 0; a < ix.size(); ++a) {
      r(static_cast<Eigen::Index>(a)) = f(ix[a]);
      for (std::size_t b = 0; b < iu.size(); ++b)
        J(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = B(ix[a], iu[b]);
    }
    norm = r.norm();
    if (!std::isfinite(norm)) break;
    if (norm <= 1e-12 * (1.0 + u.norm())) return u;
    const Eigen::VectorXd step = J.colPivHouseholderQr().solve(-r);
    if (!step.allFinite()) break;
    for (std::size_t b = 0; b < iu.size(); ++b) u(iu[b]) += step(static_cast<Eigen::Index>(b));
  }
  if (std::isfinite(norm) && norm <= 1e-9 * (1.0 + u.norm())) return u;  // least-squares trim
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "no values of the trim inputs make the listed derivatives vanish at the operating state "
                "(residual %g); check that these inputs act on those states, or give operating_point.input",
                norm);
  throw InputError("model.operating_point.trim", buf);
}

class EquationPlant final : public Plant {
 public:
  EquationPlant(const Equations& e, const NonlinearModelSpec& spec, const ModelParameters& params) : e_(e) {
    const int nx = e_.compiled->nx(), nu = e_.compiled->nu();
    p_.resize(static_cast<Eigen::Index>(e_.parameters.size()));
    for (std::size_t i = 0; i < e_.parameters.size(); ++i)
      p_(static_cast<Eigen::Index>(i)) = params.get(e_.parameters[i]);
    x_op_ = user_model_detail::operating_vector(spec.operating_point.state, nx, "model.operating_point.state",
                                                e_.states, "state");
    const Eigen::VectorXd u0 = user_model_detail::operating_vector(spec.operating_point.input, nu,
                                                                   "model.operating_point.input", e_.inputs, "input");
    u_op_ = trimmed_input(e_, spec.operating_point, x_op_, u0, p_);
    for (const OutputEquation& o : spec.outputs) {
      output_names_.push_back(o.signal.name);
      output_units_.push_back(o.signal.unit);
    }
    lin_ = checked_linearization();
  }
  int nx() const override { return e_.compiled->nx(); }
  int nu() const override { return e_.compiled->nu(); }
  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    e_.compiled->dynamics(x, u, p_, xdot);
  }
  ContinuousModel linearize() const override { return lin_; }
  Eigen::VectorXd operating_state() const override { return x_op_; }
  Eigen::VectorXd operating_input() const override { return u_op_; }
  bool operating_point_is_equilibrium() const override { return equilibrium_; }
  std::vector<std::string> output_names() const override { return output_names_; }
  std::vector<std::string> output_units() const override { return output_units_; }
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>& actuator,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    e_.compiled->outputs(xs.head(nx()), actuator, p_, out);
  }

 private:
  /// x' ≈ A x + B u + c about (x_op, u_op), refused when an entry is not finite or no input acts.
  ContinuousModel checked_linearization() {
    const int nx = this->nx(), nu = this->nu();
    ContinuousModel m;
    Eigen::VectorXd f(nx);
    m.A.resize(nx, nx);
    m.B.resize(nx, nu);
    e_.compiled->dynamics(x_op_, u_op_, p_, f);
    e_.compiled->jacobians(x_op_, u_op_, p_, m.A, m.B);
    const std::string at =
        " at the operating point (" + point_text(e_.states, x_op_) + "; " + point_text(e_.inputs, u_op_) + ")";
    for (int i = 0; i < nx; ++i) {
      const std::string& key = e_.dynamics_keys[static_cast<std::size_t>(i)];
      if (!std::isfinite(f(i)))
        throw InputError(key, "evaluates to " + std::to_string(f(i)) + at +
                                  " (a division by zero?); fix the equation or move the operating point");
      for (int j = 0; j < nx + nu; ++j) {
        const double v = j < nx ? m.A(i, j) : m.B(i, j - nx);
        if (std::isfinite(v)) continue;
        const std::string& wrt =
            j < nx ? e_.states[static_cast<std::size_t>(j)] : e_.inputs[static_cast<std::size_t>(j - nx)];
        throw InputError(key,
                         "its derivative with respect to " + wrt + " is " + std::to_string(v) + at +
                             "; the model cannot be linearized there: fix the equation or move the operating point");
      }
    }
    if (m.B.cwiseAbs().maxCoeff() == 0.0)
      throw InputError("model.inputs", "no input acts on any state" + at +
                                           " (the linearized B is zero); check the equations or the operating point");
    m.c = f - m.A * x_op_ - m.B * u_op_;
    equilibrium_ = f.norm() <= 1e-9 * (1.0 + x_op_.norm() + u_op_.norm());
    m.state_names = e_.states;
    m.input_names = e_.inputs;
    return m;
  }

  Equations e_;
  Eigen::VectorXd p_, x_op_, u_op_;
  ContinuousModel lin_;
  bool equilibrium_ = true;
  std::vector<std::string> output_names_, output_units_;
};

class EquationModel final : public RobotModel {
 public:
  EquationModel(const NonlinearModelSpec& spec, const std::string& model_name) : spec_(spec), e_(compile(spec)) {
    name = model_name.empty() ? "nonlinear model" : model_name;
    title = name;
    kind = "nonlinear";
    discretization = spec.discretization;
    description = "nonlinear model written as equations, " + std::to_string(e_.states.size()) + " states, " +
                  std::to_string(e_.inputs.size()) + " inputs";
    state_names = e_.states;
    input_names = e_.inputs;
    state_units = user_model_detail::units_or_blank(spec.states, nx());
    input_units = user_model_detail::units_or_blank(spec.inputs, nu());
    for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
      const Parameter& p = spec.parameters[i];
      if (!std::isfinite(p.value))
        throw InputError("model.parameters." + p.name, "expected a finite number, got " + std::to_string(p.value));
    }
  }
  ModelParameters default_parameters() const override { return ModelParameters(spec_.parameters); }
  std::unique_ptr<Plant> make_plant(const ModelParameters& p) const override {
    return std::make_unique<EquationPlant>(e_, spec_, p);
  }

 private:
  NonlinearModelSpec spec_;
  Equations e_;
};

}  // namespace

std::shared_ptr<const RobotModel> make_nonlinear_model(const NonlinearModelSpec& spec, const std::string& name) {
  auto model = std::make_shared<EquationModel>(spec, name);
  model->make_plant(model->default_parameters());  // the operating point and linearization, checked now
  return model;
}

}  // namespace mpc
