#pragma once
// Model equations written as text, compiled once into an instruction tape that evaluates the
// dynamics x' = f(x, u, p), the outputs y = g(x, u, p) and their exact Jacobians.
//
//   ExpressionScope scope{{"theta", "theta_dot"}, {"tau"}, {"g", "l", "b"}};
//   CompiledModelEquations eq(scope, {{"model.dynamics.theta", "theta_dot"},
//                                     {"model.dynamics.theta_dot", "g/l*sin(theta) - b*theta_dot + tau"}});
//   eq.dynamics(x, u, p, xdot);  eq.jacobians(x, u, p, A, B);
//
// Syntax: numbers (2, 0.5, 1e-3), names from the scope, the constant pi, + - * / ^ (** is the
// same as ^; ^ binds tighter than unary minus and groups to the right: -x^2 = -(x^2),
// 2^3^2 = 2^9, x^-2 = 1/x^2), parentheses and the functions expression_functions() lists.
// The derivatives are symbolic (GiNaC), with respect to every state and input; the parameters
// stay run-time values, so changing one needs no recompilation.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace mpc {

/// The symbols an equation may use, in the order of x, u and p.
struct ExpressionScope {
  std::vector<std::string> states;
  std::vector<std::string> inputs;
  std::vector<std::string> parameters;
  /// Session key the lists sit under; errors about them name "<key>.states", "<key>.inputs",
  /// "<key>.parameters", and a wrong number of dynamics equations "<key>.dynamics".
  std::string key = "model";
};

/// One right-hand side and where it came from.
struct EquationText {
  std::string key;   ///< session key path, e.g. "model.dynamics.theta_dot" (the where() of errors)
  std::string text;  ///< "sin(theta)*g/l - b*theta_dot"
};

namespace expression_detail {
struct Tape;
}

/// Immutable after construction; copies share one tape. Evaluations are safe to call
/// concurrently on one object and allocate nothing after a thread's first call on the tape:
/// each thread keeps registers for the last four tapes it evaluated, with what depends on p
/// alone (m*l, (M+m)*J, ...) computed once for the p it last saw.
///
/// Cost of an evaluation: a loop over its instructions (dynamics_tape_length() for f; an
/// instruction is one or two arithmetic operations, or a libm call) plus a fixed few
/// nanoseconds. A cart-pole's f is 13 instructions and one sincos; measured, about 2.5 to 3 times
/// its hand-written C++ (the benchmark driver, not the tests, is the place to time it).
class CompiledModelEquations {
 public:
  /// dynamics[i] is the right-hand side of d states[i] / dt; outputs are y = g(x, u, p).
  /// Parses every right-hand side once, differentiates it symbolically with respect to every
  /// state and input and compiles f, df/dx, df/du, g, dg/dx and dg/du into one instruction
  /// tape with common subexpressions shared. Throws mpc::InputError whose where() is the
  /// equation's key (or the scope's list) and whose message names the problem and the fix: a
  /// syntax error (line and column, the token, the text with a caret), an unknown symbol (with
  /// the scope listed), an unknown function or a wrong argument count, a name used twice or
  /// one that clashes with a function or constant, a wrong number of equations, a constant
  /// that is complex or infinite (sqrt(-1), 1/0).
  CompiledModelEquations(const ExpressionScope& scope, const std::vector<EquationText>& dynamics,
                         const std::vector<EquationText>& outputs = {});

  int nx() const;
  int nu() const;
  int np() const;
  int ny() const;
  const ExpressionScope& scope() const;

  // Arguments: x (nx), u (nu), p (np); a wrong size throws InputError naming the argument.

  /// xdot = f(x, u, p)   (nx)
  void dynamics(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::VectorXd> xdot) const;
  /// A = df/dx (nx x nx), B = df/du (nx x nu) at (x, u, p), exact.
  void jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                 const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::MatrixXd> A,
                 Eigen::Ref<Eigen::MatrixXd> B) const;
  /// f, A and B in one pass over the tape (the work they share is done once).
  void dynamics_and_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                              const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::VectorXd> xdot,
                              Eigen::Ref<Eigen::MatrixXd> A, Eigen::Ref<Eigen::MatrixXd> B) const;
  /// y = g(x, u, p)   (ny)
  void outputs(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
               const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::VectorXd> y) const;
  /// C = dg/dx (ny x nx), D = dg/du (ny x nu), exact.
  void output_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                        const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::MatrixXd> C,
                        Eigen::Ref<Eigen::MatrixXd> D) const;

  /// The symbolic derivative d f_row / d x_col (or d u_col when wrt_input), in the equations'
  /// own syntax (it parses back): "cos(theta)" for sin(theta) and theta; "0" for no dependence.
  const std::string& derivative_text(int row, int col, bool wrt_input) const;

  /// Instructions in the whole tape (f, its Jacobians, g and its Jacobians, shared work
  /// counted once; loading x, u, p and constants not counted).
  int tape_length() const;
  /// Instructions dynamics() runs (the part of the tape f needs).
  int dynamics_tape_length() const;

 private:
  ExpressionScope scope_;
  std::shared_ptr<const expression_detail::Tape> tape_;
};

/// The function names equations may use, with their argument counts in expression_usage().
const std::vector<std::string>& expression_functions();
/// One line per function for help text: "atan2(y, x)", "min(a, b)", ...
const std::vector<std::string>& expression_usage();

}  // namespace mpc
