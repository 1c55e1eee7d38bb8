// The tape evaluator: copy x, u, p and the constants into the registers, then one loop over the
// program's instructions. Nothing here allocates or writes outside the registers it is given.
#include <algorithm>
#include <cmath>

#include "expression_tape.hpp"

namespace mpc::expression_detail {

namespace {

inline void execute(const Instruction& in, double* r) {
  const double a = r[in.a];
  double& out = r[in.dst];
  switch (in.op) {
    case Op::add:
      out = a + r[in.b];
      break;
    case Op::sub:
      out = a - r[in.b];
      break;
    case Op::mul:
      out = a * r[in.b];
      break;
    case Op::div:
      out = a / r[in.b];
      break;
    case Op::neg:
      out = -a;
      break;
    case Op::recip:
      out = 1.0 / a;
      break;
    case Op::sqrt:
      out = std::sqrt(a);
      break;
    case Op::pow:
      out = std::pow(a, r[in.b]);
      break;
    case Op::sin:
      out = std::sin(a);
      break;
    case Op::cos:
      out = std::cos(a);
      break;
    case Op::sincos:  // one call to sincos: the compiler sees both of one argument
      out = std::sin(a);
      r[in.b] = std::cos(a);
      break;
    case Op::tan:
      out = std::tan(a);
      break;
    case Op::asin:
      out = std::asin(a);
      break;
    case Op::acos:
      out = std::acos(a);
      break;
    case Op::atan:
      out = std::atan(a);
      break;
    case Op::atan2:
      out = std::atan2(a, r[in.b]);
      break;
    case Op::sinh:
      out = std::sinh(a);
      break;
    case Op::cosh:
      out = std::cosh(a);
      break;
    case Op::tanh:
      out = std::tanh(a);
      break;
    case Op::exp:
      out = std::exp(a);
      break;
    case Op::log:
      out = std::log(a);
      break;
    case Op::abs:
      out = std::fabs(a);
      break;
    case Op::sign:
      out = a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0);
      break;
    case Op::min:
      out = std::fmin(a, r[in.b]);
      break;
    case Op::max:
      out = std::fmax(a, r[in.b]);
      break;
  }
}

}  // namespace

double fold(Op op, double a, double b) {
  double r[3] = {a, b, 0.0};
  execute({op, 2, 0, 1}, r);
  return r[2];
}

void run(const Tape& tape, const Program& program, const double* x, const double* u, const double* p, double* r) {
  std::copy_n(x, tape.nx, r);
  std::copy_n(u, tape.nu, r + tape.nx);
  std::copy_n(p, tape.np, r + tape.nx + tape.nu);
  for (const Constant& c : program.constants) r[c.reg] = c.value;
  for (const Instruction& in : program.code) execute(in, r);
}

}  // namespace mpc::expression_detail
