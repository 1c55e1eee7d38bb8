#pragma once
// The instruction tape of CompiledModelEquations (private to the model room; no GiNaC here).
//
// Registers: [x (nx) | u (nu) | p (np) | one register per constant or instruction]. Every
// instruction writes its own register (dst) from at most two operand registers (a, b), in an
// order where operands come first, so a program is a straight loop. A Program is the part of
// the tape one evaluation needs (f alone, f with its Jacobians, ...): its constants, its
// instructions and where its results go.
#include <cstdint>
#include <string>
#include <vector>

namespace mpc::expression_detail {

enum class Op : std::uint8_t {
  add,
  sub,
  mul,
  div,
  neg,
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
};

/// Whether `op` reads its second operand register b (sincos writes b instead).
constexpr bool is_binary(Op op) {
  return op == Op::add || op == Op::sub || op == Op::mul || op == Op::div || op == Op::pow || op == Op::atan2 ||
         op == Op::min || op == Op::max;
}

struct Instruction {
  Op op;
  std::int32_t dst;  ///< register written
  std::int32_t a;    ///< first operand register
  std::int32_t b;    ///< second operand register (binary ops), cos's register (sincos), else -1
};

/// Where a program's result register goes: entry (row, col) of destination `target`
/// (0, 1, 2 in the order of the evaluating function's output arguments).
struct Output {
  std::int32_t reg;
  std::int32_t target;
  std::int32_t row;
  std::int32_t col;
};

struct Constant {
  std::int32_t reg;
  double value;
};

struct Program {
  std::vector<Constant> constants;  ///< set before the code runs
  std::vector<Instruction> code;
  std::vector<Output> outputs;
};

struct Tape {
  int nx = 0, nu = 0, np = 0, ny = 0;
  int registers = 0;  ///< inputs + constants + instructions
  int length = 0;     ///< instructions in the whole tape
  Program f;          ///< targets: xdot
  Program jac;        ///< targets: A, B
  Program f_jac;      ///< targets: xdot, A, B
  Program g;          ///< targets: y
  Program g_jac;      ///< targets: C, D
  /// d f_row / d (x, u)_col as text, row-major nx x (nx + nu).
  std::vector<std::string> derivative_texts;
};

/// The value of one instruction on the values a (and b) of its operands: the compiler folds
/// constants with it, so a folded constant is what the tape would have computed.
double fold(Op op, double a, double b);

/// Runs `program` on registers `r` (at least tape.registers doubles): loads x, u, p and the
/// program's constants, then its instructions.
void run(const Tape& tape, const Program& program, const double* x, const double* u, const double* p, double* r);

}  // namespace mpc::expression_detail
