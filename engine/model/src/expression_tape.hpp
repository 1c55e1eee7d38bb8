#pragma once
// The instruction tape of CompiledModelEquations (private to the model room; no GiNaC here).
//
// Registers: [x (nx) | u (nu) | p (np) | one register per constant or instruction]. Every
// instruction writes its own register (dst) from at most two operand registers (a, b), in an
// order where operands come first, so a program is a straight loop.
//
// The tape runs in two stages. The parameter stage (Tape::parameters) sets the constants and
// computes everything that depends on p alone (m*l, (M+m)*J, ...); it runs when a thread first
// evaluates the tape and again only when p changes, its results staying in the thread's
// registers. Each evaluation then runs one Program: the rest of the part of the tape it needs
// (f alone, f with its Jacobians, ...), and writes its outputs.
#include <cstdint>
#include <string>
#include <vector>

namespace mpc::expression_detail {

enum class Op : std::uint8_t {
  add,
  sub,
  mul,
  div,
  neg,    ///< only where a negated value must be one register (sqrt(-a), exp(-a))
  recip,  ///< 1 / a
  sqrt,
  pow,  ///< a ^ b, any real b
  sin,
  cos,
  sincos,  ///< dst = sin(a), b = cos(a): a sin and a cos of one register in a program, fused
  tan,
  asin,
  acos,
  atan,
  atan2,  ///< atan2(a, b) = atan2(y, x)
  sinh,
  cosh,
  tanh,
  exp,
  log,
  abs,
  sign,  ///< -1, 0 or 1
  min,
  max,
  // Two of add, sub, mul, div in one instruction, where a program has no other use for the inner
  // one's result: dst = (a inner b) outer c, or c outer (a inner b); fused() names them.
  fused_first,
  fused_last = fused_first + 31,
};

/// Whether `op` reads its second operand register b (sincos writes b instead).
constexpr bool is_binary(Op op) {
  return op == Op::add || op == Op::sub || op == Op::mul || op == Op::div || op == Op::pow || op == Op::atan2 ||
         op == Op::min || op == Op::max || op >= Op::fused_first;
}

/// add, sub, mul or div.
constexpr bool is_arithmetic(Op op) { return op <= Op::div; }

/// The op computing (a inner b) outer c, or with `inner_first` false c outer (a inner b).
constexpr int fused_code(int inner, int outer, bool inner_first) {
  return static_cast<int>(Op::fused_first) + (inner * 4 + outer) * 2 + (inner_first ? 0 : 1);
}
constexpr Op fused(Op inner, Op outer, bool inner_first) {
  return static_cast<Op>(fused_code(static_cast<int>(inner), static_cast<int>(outer), inner_first));
}

struct Instruction {
  Op op;
  std::int32_t dst;     ///< register written
  std::int32_t a;       ///< first operand register
  std::int32_t b;       ///< second operand register (binary ops), cos's register (sincos), else -1
  std::int32_t c = -1;  ///< third operand register (fused ops)
};

/// Where a program's result goes: sign times register reg into entry (row, col) of destination
/// `target` (0, 1, 2 in the order of the evaluating function's output arguments).
struct Output {
  std::int32_t reg;
  std::int32_t target;
  std::int32_t row;
  std::int32_t col;
  double sign = 1.0;  ///< -1 for a value the register holds negated
};

struct Constant {
  std::int32_t reg;
  double value;
};

struct Program {
  std::vector<std::int32_t> loads;  ///< the x and u registers the code reads (register i is x_i or u_{i-nx})
  std::vector<Instruction> code;
  std::vector<Output> outputs;
};

struct ParameterStage {
  std::vector<Constant> constants;
  std::vector<Instruction> code;  ///< every instruction of the tape that depends on p alone
};

struct Tape {
  std::uint64_t id = 0;  ///< unique per compilation (a thread's registers remember whose they hold)
  int nx = 0, nu = 0, np = 0, ny = 0;
  int registers = 0;  ///< inputs + constants + instructions
  int length = 0;     ///< instructions in the whole tape
  ParameterStage parameters;
  Program f;      ///< targets: xdot
  Program jac;    ///< targets: A, B
  Program f_jac;  ///< targets: xdot, A, B
  Program g;      ///< targets: y
  Program g_jac;  ///< targets: C, D
  /// d f_row / d (x, u)_col as text, row-major nx x (nx + nu).
  std::vector<std::string> derivative_texts;
};

/// The value of one instruction on the values a (and b) of its operands: the compiler folds
/// constants with it, so a folded constant is what the tape would have computed.
double fold(Op op, double a, double b);

/// Runs the parameter stage on registers `r` (at least tape.registers doubles): loads p and the
/// constants, computes what depends on p alone.
void run_parameters(const Tape& tape, const double* p, double* r);

/// Runs `program` on registers `r` that hold the parameter stage's results for the same p:
/// loads the x and u it reads, then its instructions.
void run(const Program& program, int nx, const double* x, const double* u, double* r);

}  // namespace mpc::expression_detail
