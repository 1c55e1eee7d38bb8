// Linear models given as matrices in a session (see user_model.hpp).
#include <cmath>
#include <cstdio>

#include "mpc/common/error.hpp"
#include "mpc/model/user_model.hpp"
#include "user_model_common.hpp"

namespace mpc {
namespace {

std::string shape(const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

void require_shape(const MatrixSource& m, const char* key, Eigen::Index rows, Eigen::Index cols, const char* rows_what,
                   const char* cols_what) {
  const std::string where = std::string("model.") + key;
  if (m.value.rows() != rows) {
    throw InputError(where, "expected " + std::to_string(rows) + " rows (one per " + rows_what + "), got " +
                                std::to_string(m.value.rows()) + " (" + shape(m.value) + ")");
  }
  if (m.value.cols() != cols) {
    throw InputError(where, "expected " + std::to_string(cols) + " columns (one per " + cols_what + "), got " +
                                std::to_string(m.value.cols()) + " (" + shape(m.value) + ")");
  }
  user_model_detail::require_finite(m.value, where);
}

/// A as given: square and non-empty.
int state_count(const LinearModelSpec& spec) {
  if (!spec.A.given()) throw InputError("model.A", "missing; give the state matrix as rows, or a file");
  const Eigen::MatrixXd& A = spec.A.value;
  if (A.rows() == 0 || A.rows() != A.cols())
    throw InputError("model.A", "expected a square matrix (one row and one column per state), got " + shape(A));
  user_model_detail::require_finite(A, "model.A");
  return static_cast<int>(A.rows());
}

/// The continuous or discrete model the spec describes, checked.
struct CheckedLinear {
  Eigen::MatrixXd A, B, C, D;
  Eigen::VectorXd c;
};

CheckedLinear check_linear(const LinearModelSpec& spec) {
  const int nx = state_count(spec);
  if (!spec.B.given()) throw InputError("model.B", "missing; give the input matrix (one row per state)");
  const Eigen::Index nu = spec.B.value.cols();
  if (nu == 0) throw InputError("model.B", "expected at least one column (one per input), got none");
  require_shape(spec.B, "B", nx, nu, "state", "input");
  CheckedLinear m{spec.A.value, spec.B.value, {}, {}, Eigen::VectorXd::Zero(nx)};
  if (spec.c.given()) {
    const Eigen::MatrixXd& c = spec.c.value;
    const bool vector = (c.cols() == 1 && c.rows() == nx) || (c.rows() == 1 && c.cols() == nx);
    if (!vector)
      throw InputError("model.c", "expected " + std::to_string(nx) + " entries (one per state), got " + shape(c));
    user_model_detail::require_finite(c, "model.c");
    m.c = Eigen::Map<const Eigen::VectorXd>(c.data(), nx);
  }
  if (spec.C.given()) {
    const Eigen::Index ny = spec.C.value.rows();
    require_shape(spec.C, "C", ny, nx, "output", "state");
    m.C = spec.C.value;
    if (spec.D.given()) {
      require_shape(spec.D, "D", ny, nu, "output", "input");
      m.D = spec.D.value;
    } else {
      m.D = Eigen::MatrixXd::Zero(ny, nu);
    }
  } else if (spec.D.given()) {
    throw InputError("model.D", "D without C; give the output matrix C (one row per output) as well");
  }
  return m;
}

class LinearUserPlant final : public Plant {
 public:
  LinearUserPlant(CheckedLinear m, const LinearModelSpec& spec, const std::vector<std::string>& state_names,
                  const std::vector<std::string>& input_names)
      : m_(std::move(m)) {
    const int nx = static_cast<int>(m_.A.rows()), nu = static_cast<int>(m_.B.cols());
    x_op_ = user_model_detail::operating_vector(spec.operating_point.state, nx, "model.operating_point.state",
                                                state_names, "state");
    u_op_ = user_model_detail::operating_vector(spec.operating_point.input, nu, "model.operating_point.input",
                                                input_names, "input");
    for (const SignalInfo& o : spec.outputs) output_units_.push_back(o.unit);
    output_names_ = user_model_detail::names_or_numbered(signal_names(spec.outputs), static_cast<int>(m_.C.rows()), "y",
                                                         "model.outputs", "output");
    if (output_units_.size() != output_names_.size()) output_units_.assign(output_names_.size(), "");
    if (spec.discrete) {
      discrete_.A = m_.A;
      discrete_.B = m_.B;
      discrete_.c = m_.c;
      discrete_.dt = spec.dt;
      discrete_.state_names = state_names;
      discrete_.input_names = input_names;
      is_discrete_ = true;
    }
  }
  int nx() const override { return static_cast<int>(m_.A.rows()); }
  int nu() const override { return static_cast<int>(m_.B.cols()); }

  void dynamics(double, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                Eigen::Ref<Eigen::VectorXd> xdot) const override {
    if (is_discrete_) {
      xdot.setConstant(std::nan(""));  // a discrete-time model has no derivative
      return;
    }
    xdot.noalias() = m_.A * x;
    xdot.noalias() += m_.B * u;
    xdot += m_.c;
  }

  ContinuousModel linearize() const override {
    ContinuousModel cm;
    if (is_discrete_) return cm;  // the MPC uses discrete_model()
    cm.A = m_.A;
    cm.B = m_.B;
    cm.c = m_.c;
    return cm;
  }
  const LinearModel* discrete_model() const override { return is_discrete_ ? &discrete_ : nullptr; }
  Eigen::VectorXd operating_state() const override { return x_op_; }
  Eigen::VectorXd operating_input() const override { return u_op_; }

  std::vector<std::string> output_names() const override { return output_names_; }
  std::vector<std::string> output_units() const override { return output_units_; }
  void outputs(double, const Eigen::Ref<const Eigen::VectorXd>& xs, const Eigen::Ref<const Eigen::VectorXd>& actuator,
               Eigen::Ref<Eigen::VectorXd> out) const override {
    out.noalias() = m_.C * xs.head(nx());
    out.noalias() += m_.D * actuator;
  }

 private:
  CheckedLinear m_;
  bool is_discrete_ = false;
  LinearModel discrete_;
  Eigen::VectorXd x_op_, u_op_;
  std::vector<std::string> output_names_, output_units_;
};

class LinearUserModel final : public RobotModel {
 public:
  LinearUserModel(const LinearModelSpec& spec, const std::string& model_name) : spec_(spec) {
    checked_ = check_linear(spec);
    const int nx = static_cast<int>(checked_.A.rows()), nu = static_cast<int>(checked_.B.cols());
    if (spec.discrete && !(spec.dt > 0))
      throw InputError("model.dt", "a discrete-time model needs its sample time: give model.dt in seconds (> 0)");
    name = model_name.empty() ? "linear model" : model_name;
    title = name;
    kind = "linear";
    discretization = spec.discrete ? "discrete" : spec.discretization;
    description = std::string(spec.discrete ? "discrete-time" : "continuous-time") + " linear model, " +
                  std::to_string(nx) + " states, " + std::to_string(nu) + " inputs";
    state_names = user_model_detail::names_or_numbered(signal_names(spec.states), nx, "x", "model.states", "state");
    input_names = user_model_detail::names_or_numbered(signal_names(spec.inputs), nu, "u", "model.inputs", "input");
    state_units = user_model_detail::units_or_blank(spec.states, nx);
    input_units = user_model_detail::units_or_blank(spec.inputs, nu);
    if (!spec.outputs.empty() && static_cast<Eigen::Index>(spec.outputs.size()) != checked_.C.rows())
      throw InputError("model.outputs", "expected " + std::to_string(checked_.C.rows()) +
                                            " outputs (one per row of C), got " + std::to_string(spec.outputs.size()));
    LinearUserPlant probe(checked_, spec_, state_names, input_names);  // checks the operating point
  }
  ModelParameters default_parameters() const override { return {}; }
  std::unique_ptr<Plant> make_plant(const ModelParameters&) const override {
    return std::make_unique<LinearUserPlant>(checked_, spec_, state_names, input_names);
  }

 private:
  LinearModelSpec spec_;
  CheckedLinear checked_;
};

}  // namespace

std::shared_ptr<const RobotModel> make_linear_model(const LinearModelSpec& spec, const std::string& name) {
  return std::make_shared<LinearUserModel>(spec, name);
}

}  // namespace mpc
