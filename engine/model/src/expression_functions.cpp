// The functions model equations may call: their table, the GiNaC functions GiNaC itself does
// not have (abs with sign as its derivative, sign, min, max) and the map from a GiNaC function
// back to a tape instruction.
#include <array>

#include "expression_symbolic.hpp"

namespace mpc::expression_detail {

namespace {

using GiNaC::ex;
using GiNaC::function;

constexpr std::array<FunctionInfo, 18> kFunctions{{
    {"sin", 1, "sin(a)", Op::sin},
    {"cos", 1, "cos(a)", Op::cos},
    {"tan", 1, "tan(a)", Op::tan},
    {"asin", 1, "asin(a)", Op::asin},
    {"acos", 1, "acos(a)", Op::acos},
    {"atan", 1, "atan(a)", Op::atan},
    {"atan2", 2, "atan2(y, x)", Op::atan2},
    {"sinh", 1, "sinh(a)", Op::sinh},
    {"cosh", 1, "cosh(a)", Op::cosh},
    {"tanh", 1, "tanh(a)", Op::tanh},
    {"exp", 1, "exp(a)", Op::exp},
    {"log", 1, "log(a) (natural)", Op::log},
    {"sqrt", 1, "sqrt(a)", Op::sqrt},
    {"abs", 1, "abs(a)", Op::abs},
    {"pow", 2, "pow(a, b) (a^b)", Op::pow},
    {"min", 2, "min(a, b)", Op::min},
    {"max", 2, "max(a, b)", Op::max},
    {"sign", 1, "sign(a) (-1, 0 or 1)", Op::sign},
}};

bool is_real_number(const ex& e) { return GiNaC::is_exactly_a<GiNaC::numeric>(e) && e.info(GiNaC::info_flags::real); }
const GiNaC::numeric& number(const ex& e) { return GiNaC::ex_to<GiNaC::numeric>(e); }

// GiNaC's own abs differentiates to x/abs(x) (undefined at 0) and has no sign, min or max, so
// these four are ours. Each evaluates numbers and holds anything else; the derivatives are
// d abs(a) = sign(a) da, d sign(a) = 0, d max(a, b) = (1 + sign(a - b))/2 da + (1 - sign(a - b))/2 db
// (at a tie the mean of the two one-sided derivatives) and min likewise. Registered on first use.
unsigned abs_serial();
unsigned sign_serial();
unsigned min_serial();
unsigned max_serial();

ex sign_of(const ex& a) { return function(sign_serial(), a); }

ex abs_eval(const ex& a) {
  if (is_real_number(a)) return GiNaC::abs(number(a));
  return function(abs_serial(), a).hold();
}
ex abs_derivative(const ex& a, unsigned) { return sign_of(a); }

ex sign_eval(const ex& a) {
  if (is_real_number(a)) return number(a).is_zero() ? 0 : (number(a).is_positive() ? 1 : -1);
  return function(sign_serial(), a).hold();
}
ex sign_derivative(const ex&, unsigned) { return 0; }

ex min_eval(const ex& a, const ex& b) {
  if (is_real_number(a) && is_real_number(b)) return number(a) < number(b) ? a : b;
  if (a.is_equal(b)) return a;
  return function(min_serial(), a, b).hold();
}
ex min_derivative(const ex& a, const ex& b, unsigned param) {
  return param == 0 ? (1 - sign_of(a - b)) / 2 : (1 + sign_of(a - b)) / 2;
}

ex max_eval(const ex& a, const ex& b) {
  if (is_real_number(a) && is_real_number(b)) return number(a) < number(b) ? b : a;
  if (a.is_equal(b)) return a;
  return function(max_serial(), a, b).hold();
}
ex max_derivative(const ex& a, const ex& b, unsigned param) {
  return param == 0 ? (1 + sign_of(a - b)) / 2 : (1 - sign_of(a - b)) / 2;
}

unsigned abs_serial() {
  static const unsigned serial =
      function::register_new(GiNaC::function_options("mpc_abs", 1).eval_func(abs_eval).derivative_func(abs_derivative));
  return serial;
}
unsigned sign_serial() {
  static const unsigned serial = function::register_new(
      GiNaC::function_options("mpc_sign", 1).eval_func(sign_eval).derivative_func(sign_derivative));
  return serial;
}
unsigned min_serial() {
  static const unsigned serial =
      function::register_new(GiNaC::function_options("mpc_min", 2).eval_func(min_eval).derivative_func(min_derivative));
  return serial;
}
unsigned max_serial() {
  static const unsigned serial =
      function::register_new(GiNaC::function_options("mpc_max", 2).eval_func(max_eval).derivative_func(max_derivative));
  return serial;
}

/// GiNaC function serial → the function equations write.
const std::map<unsigned, const FunctionInfo*>& by_serial() {
  static const std::map<unsigned, const FunctionInfo*> table = [] {
    std::map<unsigned, const FunctionInfo*> t;
    auto add = [&t](unsigned serial, std::string_view name) { t[serial] = find_function(name); };
    add(GiNaC::sin_SERIAL::serial, "sin");
    add(GiNaC::cos_SERIAL::serial, "cos");
    add(GiNaC::tan_SERIAL::serial, "tan");
    add(GiNaC::asin_SERIAL::serial, "asin");
    add(GiNaC::acos_SERIAL::serial, "acos");
    add(GiNaC::atan_SERIAL::serial, "atan");
    add(GiNaC::atan2_SERIAL::serial, "atan2");
    add(GiNaC::sinh_SERIAL::serial, "sinh");
    add(GiNaC::cosh_SERIAL::serial, "cosh");
    add(GiNaC::tanh_SERIAL::serial, "tanh");
    add(GiNaC::exp_SERIAL::serial, "exp");
    add(GiNaC::log_SERIAL::serial, "log");
    add(abs_serial(), "abs");
    add(sign_serial(), "sign");
    add(min_serial(), "min");
    add(max_serial(), "max");
    return t;
  }();
  return table;
}

}  // namespace

std::mutex& ginac_mutex() {
  static std::mutex m;
  return m;
}

std::span<const FunctionInfo> function_table() { return kFunctions; }

const FunctionInfo* find_function(std::string_view name) {
  for (const FunctionInfo& f : kFunctions) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

ex make_call(const FunctionInfo& f, const GiNaC::exvector& a) {
  switch (f.op) {
    case Op::sin:
      return GiNaC::sin(a[0]);
    case Op::cos:
      return GiNaC::cos(a[0]);
    case Op::tan:
      return GiNaC::tan(a[0]);
    case Op::asin:
      return GiNaC::asin(a[0]);
    case Op::acos:
      return GiNaC::acos(a[0]);
    case Op::atan:
      return GiNaC::atan(a[0]);
    case Op::atan2:
      return GiNaC::atan2(a[0], a[1]);
    case Op::sinh:
      return GiNaC::sinh(a[0]);
    case Op::cosh:
      return GiNaC::cosh(a[0]);
    case Op::tanh:
      return GiNaC::tanh(a[0]);
    case Op::exp:
      return GiNaC::exp(a[0]);
    case Op::log:
      return GiNaC::log(a[0]);
    case Op::sqrt:
      return GiNaC::sqrt(a[0]);
    case Op::pow:
      return GiNaC::pow(a[0], a[1]);
    case Op::abs:
      return function(abs_serial(), a[0]);
    case Op::sign:
      return function(sign_serial(), a[0]);
    case Op::min:
      return function(min_serial(), a[0], a[1]);
    case Op::max:
      return function(max_serial(), a[0], a[1]);
    default:
      break;
  }
  throw std::logic_error("make_call: no GiNaC expression for " + std::string(f.name));
}

bool function_op(const GiNaC::function& f, Op& op) {
  const auto it = by_serial().find(f.get_serial());
  if (it == by_serial().end()) return false;
  op = it->second->op;
  return true;
}

std::string function_name(const GiNaC::function& f) {
  const auto it = by_serial().find(f.get_serial());
  return it == by_serial().end() ? f.get_name() : std::string(it->second->name);
}

}  // namespace mpc::expression_detail

namespace mpc {

const std::vector<std::string>& expression_functions() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& f : expression_detail::function_table()) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

const std::vector<std::string>& expression_usage() {
  static const std::vector<std::string> lines = [] {
    std::vector<std::string> v;
    for (const auto& f : expression_detail::function_table()) v.emplace_back(f.usage);
    return v;
  }();
  return lines;
}

}  // namespace mpc
