// The tape evaluator: load the inputs into the registers, then one loop over the instructions.
// Nothing here allocates or writes outside the registers it is given.
#include <cmath>

#include "expression_tape.hpp"

namespace mpc::expression_detail {

namespace {

constexpr int code(Op op) { return static_cast<int>(op); }

/// x op y for op = add, sub, mul, div (0 .. 3).
template <int op>
inline double arithmetic(double x, double y) {
  if constexpr (op == 0) return x + y;
  if constexpr (op == 1) return x - y;
  if constexpr (op == 2) return x * y;
  if constexpr (op == 3) return x / y;
}

// The cases of the fused ops with inner op i: (a i b) o c and c o (a i b) for o = add .. div.
#define MPC_FUSED_PAIR(i, o)                                 \
  case fused_code(i, o, true):                               \
    out = arithmetic<o>(arithmetic<i>(a, r[in.b]), r[in.c]); \
    break;                                                   \
  case fused_code(i, o, false):                              \
    out = arithmetic<o>(r[in.c], arithmetic<i>(a, r[in.b])); \
    break;
#define MPC_FUSED(i) MPC_FUSED_PAIR(i, 0) MPC_FUSED_PAIR(i, 1) MPC_FUSED_PAIR(i, 2) MPC_FUSED_PAIR(i, 3)

inline void execute(const Instruction& in, double* r) {
  const double a = r[in.a];
  double& out = r[in.dst];
  switch (static_cast<int>(in.op)) {
    case code(Op::add):
      out = a + r[in.b];
      break;
    case code(Op::sub):
      out = a - r[in.b];
      break;
    case code(Op::mul):
      out = a * r[in.b];
      break;
    case code(Op::div):
      out = a / r[in.b];
      break;
    case code(Op::neg):
      out = -a;
      break;
    case code(Op::recip):
      out = 1.0 / a;
      break;
    case code(Op::sqrt):
      out = std::sqrt(a);
      break;
    case code(Op::pow):
      out = std::pow(a, r[in.b]);
      break;
    case code(Op::sin):
      out = std::sin(a);
      break;
    case code(Op::cos):
      out = std::cos(a);
      break;
    case code(Op::sincos):  // one call to sincos: the compiler sees both of one argument
      out = std::sin(a);
      r[in.b] = std::cos(a);
      break;
    case code(Op::tan):
      out = std::tan(a);
      break;
    case code(Op::asin):
      out = std::asin(a);
      break;
    case code(Op::acos):
      out = std::acos(a);
      break;
    case code(Op::atan):
      out = std::atan(a);
      break;
    case code(Op::atan2):
      out = std::atan2(a, r[in.b]);
      break;
    case code(Op::sinh):
      out = std::sinh(a);
      break;
    case code(Op::cosh):
      out = std::cosh(a);
      break;
    case code(Op::tanh):
      out = std::tanh(a);
      break;
    case code(Op::exp):
      out = std::exp(a);
      break;
    case code(Op::log):
      out = std::log(a);
      break;
    case code(Op::abs):
      out = std::fabs(a);
      break;
    case code(Op::sign):
      out = a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0);
      break;
    case code(Op::min):
      out = std::fmin(a, r[in.b]);
      break;
    case code(Op::max):
      out = std::fmax(a, r[in.b]);
      break;
      MPC_FUSED(0)
      MPC_FUSED(1)
      MPC_FUSED(2)
      MPC_FUSED(3)
    default:
      __builtin_unreachable();  // every op has its case: no range check before the jump table
  }
}

#undef MPC_FUSED
#undef MPC_FUSED_PAIR

}  // namespace

double fold(Op op, double a, double b) {
  double r[4] = {a, b, 0.0, 0.0};
  execute({op, 3, 0, 1, 2}, r);
  return r[3];
}

void run_parameters(const Tape& tape, const double* p, double* r) {
  double* rp = r + tape.nx + tape.nu;
  for (int i = 0; i < tape.np; ++i) rp[i] = p[i];
  for (const Constant& c : tape.parameters.constants) r[c.reg] = c.value;
  for (const Instruction& in : tape.parameters.code) execute(in, r);
}

void run(const Program& program, int nx, const double* x, const double* u, double* r) {
  for (const std::int32_t i : program.loads) r[i] = i < nx ? x[i] : u[i - nx];
  for (const Instruction& in : program.code) execute(in, r);
}

}  // namespace mpc::expression_detail
