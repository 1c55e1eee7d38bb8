// CompiledModelEquations: parse and differentiate under GiNaC's lock, compile the tape, and
// evaluate its programs on per-thread registers that keep the parameter stage's results.
#include "mpc/model/expression.hpp"

#include <array>
#include <atomic>
#include <bit>

#include "expression_symbolic.hpp"
#include "mpc/common/error.hpp"

namespace mpc {

namespace {

using expression_detail::Output;
using expression_detail::Program;
using expression_detail::Tape;

std::string count_text(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// d e / d s, with GiNaC's failures as an InputError at the equation.
GiNaC::ex derivative(const GiNaC::ex& e, const GiNaC::ex& s, const std::string& name, const std::string& key) {
  try {
    return e.diff(GiNaC::ex_to<GiNaC::symbol>(s));
  } catch (const std::exception& error) {
    throw InputError(key, "cannot differentiate with respect to " + name + ": " + error.what());
  }
}

/// Compiles equations `rhs` (already parsed) as target `first_target` and their Jacobians as
/// the next two targets (d/dx, d/du); fills the derivative texts when `texts` is given.
void compile_with_jacobians(expression_detail::TapeCompiler& compiler, const expression_detail::Symbols& symbols,
                            const std::vector<GiNaC::ex>& rhs, const std::vector<EquationText>& equations, int nx,
                            int nu, std::vector<Output>& values, std::vector<Output>& jacobians,
                            std::vector<std::string>* texts) {
  for (std::size_t i = 0; i < rhs.size(); ++i) {
    const auto row = static_cast<std::int32_t>(i);
    const expression_detail::Value v = compiler.compile(rhs[i], equations[i].key);
    values.push_back({v.reg, 0, row, 0, v.negated ? -1.0 : 1.0});
    for (int j = 0; j < nx + nu; ++j) {
      const auto& name = symbols.names[static_cast<std::size_t>(j)];
      const GiNaC::ex d = derivative(rhs[i], symbols.all[static_cast<std::size_t>(j)], name, equations[i].key);
      if (texts) texts->push_back(expression_detail::to_text(d));
      if (d.is_zero()) continue;
      const bool wrt_state = j < nx;
      const expression_detail::Value dv = compiler.compile(d, equations[i].key);
      jacobians.push_back({dv.reg, wrt_state ? 0 : 1, row, wrt_state ? j : j - nx, dv.negated ? -1.0 : 1.0});
    }
  }
}

/// The same outputs with every target moved up by `by` (to follow another program's).
std::vector<Output> shifted(std::vector<Output> outputs, std::int32_t by) {
  for (Output& o : outputs) o.target += by;
  return outputs;
}

std::shared_ptr<const Tape> build_tape(const ExpressionScope& scope, const std::vector<EquationText>& dynamics,
                                       const std::vector<EquationText>& outputs) {
  // Every GiNaC object lives inside this function, under the lock the caller holds.
  const expression_detail::Symbols symbols = expression_detail::make_symbols(scope);
  if (scope.states.empty()) throw InputError(scope.key + ".states", "a model needs at least one state");
  if (dynamics.size() != scope.states.size()) {
    throw InputError(scope.key + ".dynamics", "expected " + count_text(scope.states.size(), "equation", "equations") +
                                                  ", one per state (" + join(scope.states) + "), got " +
                                                  std::to_string(dynamics.size()));
  }
  auto tape = std::make_shared<Tape>();
  tape->nx = static_cast<int>(scope.states.size());
  tape->nu = static_cast<int>(scope.inputs.size());
  tape->np = static_cast<int>(scope.parameters.size());
  tape->ny = static_cast<int>(outputs.size());
  std::vector<GiNaC::ex> f, g;
  for (const auto& eq : dynamics) f.push_back(expression_detail::parse_equation(eq, symbols));
  for (const auto& eq : outputs) g.push_back(expression_detail::parse_equation(eq, symbols));

  expression_detail::TapeCompiler compiler(symbols);
  std::vector<Output> f_values, f_jacobians, g_values, g_jacobians;
  compile_with_jacobians(compiler, symbols, f, dynamics, tape->nx, tape->nu, f_values, f_jacobians,
                         &tape->derivative_texts);
  compile_with_jacobians(compiler, symbols, g, outputs, tape->nx, tape->nu, g_values, g_jacobians, nullptr);

  static std::atomic<std::uint64_t> next_id{1};
  tape->id = next_id++;
  tape->parameters = compiler.parameter_stage();
  tape->f = compiler.program(f_values);
  tape->jac = compiler.program(f_jacobians);
  std::vector<Output> both = f_values;
  for (const Output& o : shifted(f_jacobians, 1)) both.push_back(o);
  tape->f_jac = compiler.program(both);
  tape->g = compiler.program(g_values);
  tape->g_jac = compiler.program(g_jacobians);
  tape->registers = compiler.registers();
  tape->length = compiler.length();
  return tape;
}

// ---- Evaluation ------------------------------------------------------------------------------

// ---- Registers ---------------------------------------------------------------------------
// Each thread keeps registers for the last four tapes it evaluated (a plant's and a
// controller's model taking turns keep theirs), the most recent first. A slot's registers hold
// its tape's parameter stage for the p in registers [nx + nu, nx + nu + np), so the stage reruns
// only when p changes (compared bit for bit). The slots are plain data, read without a guard on
// every call; the buffers behind them belong to a per-thread owner touched only when one grows.

struct RegisterSlot {
  std::uint64_t tape;  ///< Tape::id; 0 for none
  double* values;
  std::size_t size;
  std::size_t buffer;  ///< which of the owner's buffers `values` is
};

constexpr std::size_t kSlots = 4;
thread_local RegisterSlot t_slots[kSlots] = {
    {0, nullptr, 0, 0}, {0, nullptr, 0, 1}, {0, nullptr, 0, 2}, {0, nullptr, 0, 3}};

double* grow(std::size_t buffer, std::size_t n) {
  thread_local std::array<std::vector<double>, kSlots> buffers;
  buffers[buffer].resize(n);
  return buffers[buffer].data();
}

bool same_bits(const double* a, const double* b, int n) {
  for (int i = 0; i < n; ++i) {
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  }
  return true;
}

double* registers_for(const Tape& tape, const double* p) {
  RegisterSlot& first = t_slots[0];
  if (first.tape == tape.id && same_bits(first.values + tape.nx + tape.nu, p, tape.np)) return first.values;
  // Bring the tape's slot (or the least recent one) to the front.
  std::size_t k = 0;
  while (k + 1 < kSlots && t_slots[k].tape != tape.id) ++k;
  const RegisterSlot slot = t_slots[k];
  for (; k > 0; --k) t_slots[k] = t_slots[k - 1];
  first = slot;
  if (first.tape != tape.id) {
    const auto n = static_cast<std::size_t>(tape.registers);
    if (first.size < n) {
      first.values = grow(first.buffer, n);
      first.size = n;
    }
  }
  if (first.tape != tape.id || !same_bits(first.values + tape.nx + tape.nu, p, tape.np)) {
    expression_detail::run_parameters(tape, p, first.values);
    first.tape = tape.id;
  }
  return first.values;
}

[[noreturn]] void size_error(const char* name, Eigen::Index rows, Eigen::Index cols, int expected_rows,
                             int expected_cols, bool matrix) {
  if (!matrix) {
    throw InputError(name, "expected " + std::to_string(expected_rows) + " entries, got " + std::to_string(rows));
  }
  throw InputError(name, "expected " + std::to_string(expected_rows) + " x " + std::to_string(expected_cols) +
                             ", got " + std::to_string(rows) + " x " + std::to_string(cols));
}

inline void check_size(const char* name, Eigen::Index size, int expected) {
  if (size != expected) [[unlikely]] {
    size_error(name, size, 1, expected, 1, false);
  }
}

inline void check_size(const char* name, Eigen::Index rows, Eigen::Index cols, int expected_rows, int expected_cols) {
  if (rows != expected_rows || cols != expected_cols) [[unlikely]] {
    size_error(name, rows, cols, expected_rows, expected_cols, true);
  }
}

/// One destination of a program's outputs: entry (row, col) is data[row + col * outer_stride].
struct Target {
  double* data;
  Eigen::Index outer_stride;
};

Target target(Eigen::Ref<Eigen::VectorXd>& v) { return {v.data(), v.size()}; }
Target target(Eigen::Ref<Eigen::MatrixXd>& m) {
  m.setZero();  // a program writes the structurally nonzero entries only
  return {m.data(), m.outerStride()};
}

/// Runs `program` and writes its outputs into `targets` (in the order of their target numbers).
template <std::size_t N>
void evaluate(const Tape& tape, const Program& program, const Eigen::Ref<const Eigen::VectorXd>& x,
              const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& p,
              const std::array<Target, N>& targets) {
  check_size("x", x.size(), tape.nx);
  check_size("u", u.size(), tape.nu);
  check_size("p", p.size(), tape.np);
  double* r = registers_for(tape, p.data());
  expression_detail::run(program, tape.nx, x.data(), u.data(), r);
  for (const Output& o : program.outputs) {
    const Target& t = targets[static_cast<std::size_t>(o.target)];
    t.data[o.row + o.col * t.outer_stride] = o.sign * r[o.reg];
  }
}

}  // namespace

CompiledModelEquations::CompiledModelEquations(const ExpressionScope& scope, const std::vector<EquationText>& dynamics,
                                               const std::vector<EquationText>& outputs)
    : scope_(scope) {
  std::lock_guard<std::mutex> lock(expression_detail::ginac_mutex());
  tape_ = build_tape(scope, dynamics, outputs);
}

int CompiledModelEquations::nx() const { return tape_->nx; }
int CompiledModelEquations::nu() const { return tape_->nu; }
int CompiledModelEquations::np() const { return tape_->np; }
int CompiledModelEquations::ny() const { return tape_->ny; }
const ExpressionScope& CompiledModelEquations::scope() const { return scope_; }
int CompiledModelEquations::tape_length() const { return tape_->length; }
int CompiledModelEquations::dynamics_tape_length() const { return static_cast<int>(tape_->f.code.size()); }

void CompiledModelEquations::dynamics(const Eigen::Ref<const Eigen::VectorXd>& x,
                                      const Eigen::Ref<const Eigen::VectorXd>& u,
                                      const Eigen::Ref<const Eigen::VectorXd>& p,
                                      Eigen::Ref<Eigen::VectorXd> xdot) const {
  check_size("xdot", xdot.size(), nx());
  evaluate<1>(*tape_, tape_->f, x, u, p, {target(xdot)});
}

void CompiledModelEquations::jacobians(const Eigen::Ref<const Eigen::VectorXd>& x,
                                       const Eigen::Ref<const Eigen::VectorXd>& u,
                                       const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::MatrixXd> A,
                                       Eigen::Ref<Eigen::MatrixXd> B) const {
  check_size("A", A.rows(), A.cols(), nx(), nx());
  check_size("B", B.rows(), B.cols(), nx(), nu());
  evaluate<2>(*tape_, tape_->jac, x, u, p, {target(A), target(B)});
}

void CompiledModelEquations::dynamics_and_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                    const Eigen::Ref<const Eigen::VectorXd>& u,
                                                    const Eigen::Ref<const Eigen::VectorXd>& p,
                                                    Eigen::Ref<Eigen::VectorXd> xdot, Eigen::Ref<Eigen::MatrixXd> A,
                                                    Eigen::Ref<Eigen::MatrixXd> B) const {
  check_size("xdot", xdot.size(), nx());
  check_size("A", A.rows(), A.cols(), nx(), nx());
  check_size("B", B.rows(), B.cols(), nx(), nu());
  evaluate<3>(*tape_, tape_->f_jac, x, u, p, {target(xdot), target(A), target(B)});
}

void CompiledModelEquations::outputs(const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& u,
                                     const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::VectorXd> y) const {
  check_size("y", y.size(), ny());
  evaluate<1>(*tape_, tape_->g, x, u, p, {target(y)});
}

void CompiledModelEquations::output_jacobians(const Eigen::Ref<const Eigen::VectorXd>& x,
                                              const Eigen::Ref<const Eigen::VectorXd>& u,
                                              const Eigen::Ref<const Eigen::VectorXd>& p, Eigen::Ref<Eigen::MatrixXd> C,
                                              Eigen::Ref<Eigen::MatrixXd> D) const {
  check_size("C", C.rows(), C.cols(), ny(), nx());
  check_size("D", D.rows(), D.cols(), ny(), nu());
  evaluate<2>(*tape_, tape_->g_jac, x, u, p, {target(C), target(D)});
}

const std::string& CompiledModelEquations::derivative_text(int row, int col, bool wrt_input) const {
  const int cols = wrt_input ? nu() : nx();
  if (row < 0 || row >= nx() || col < 0 || col >= cols) {
    throw InputError("derivative_text", "entry (" + std::to_string(row) + ", " + std::to_string(col) +
                                            ") is outside d f / d " + (wrt_input ? "u" : "x") + " (" +
                                            std::to_string(nx()) + " x " + std::to_string(cols) + ")");
  }
  const int j = wrt_input ? nx() + col : col;
  return tape_->derivative_texts[static_cast<std::size_t>(row * (nx() + nu()) + j)];
}

}  // namespace mpc
