// GiNaC expressions → the instruction tape. A walk over GiNaC's trees (add, mul, power,
// numeric, symbol, constant, function) that gives every distinct subexpression one register:
// sums and products become chains of add/sub and mul/div (a factor with a negative power goes
// under the division, a term with a negative coefficient is subtracted), integer powers become
// multiplications (x^3 = x*x*x, x^-2 = 1/(x*x)), half-integer ones a sqrt, other powers pow.
// Signs travel with values instead of becoming instructions. Instructions on constants are
// folded; a repeated instruction (same op and operands) is kept once. Then per program: only
// what it needs beyond the parameter stage, sin and cos of one register as one sincos, and an
// arithmetic instruction whose result one other reads fused into that one.
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <sstream>
#include <tuple>

#include "expression_symbolic.hpp"
#include "mpc/common/error.hpp"

namespace mpc::expression_detail {

namespace {

using GiNaC::ex;
using GiNaC::numeric;

bool is_real_number(const ex& e) { return GiNaC::is_exactly_a<numeric>(e) && e.info(GiNaC::info_flags::real); }

std::string text_of(const ex& e) {
  std::ostringstream out;
  out << e;
  return out.str();
}

/// A term as (numeric coefficient, the rest): -2*x*y → (-2, x*y), 3 → (3, 1), x → (1, x).
std::pair<numeric, ex> split_coefficient(const ex& term) {
  if (GiNaC::is_exactly_a<numeric>(term)) return {GiNaC::ex_to<numeric>(term), 1};
  if (!GiNaC::is_exactly_a<GiNaC::mul>(term)) return {1, term};
  numeric c = 1;
  for (std::size_t i = 0; i < term.nops(); ++i) {
    if (GiNaC::is_exactly_a<numeric>(term.op(i))) c *= GiNaC::ex_to<numeric>(term.op(i));
  }
  return {c, c.is_equal(1) ? term : ex(term / c)};
}

}  // namespace

TapeCompiler::TapeCompiler(const Symbols& symbols) {
  for (std::size_t i = 0; i < symbols.all.size(); ++i) {
    by_expression_[symbols.all[i]] = {static_cast<std::int32_t>(nodes_.size()), false};
    Node n{Node::Kind::input};
    n.parametric = symbols.kinds[i] == Symbols::Kind::parameter;
    nodes_.push_back(n);
  }
}

int TapeCompiler::dependence(std::int32_t reg) const {
  const Node& n = nodes_[static_cast<std::size_t>(reg)];
  return n.kind == Node::Kind::constant ? 0 : (n.parametric ? 1 : 2);
}

int TapeCompiler::length() const {
  return static_cast<int>(
      std::count_if(nodes_.begin(), nodes_.end(), [](const Node& n) { return n.kind == Node::Kind::instruction; }));
}

std::int32_t TapeCompiler::constant(double value) {
  if (!std::isfinite(value)) {
    throw InputError(*key_,
                     "a constant part evaluates to " + std::string(std::isnan(value) ? "nan" : "inf") +
                         " (a division by zero, an overflow or a function outside its domain); rewrite the equation");
  }
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(value == 0.0 ? 0.0 : value);  // -0 is 0
  if (const auto it = by_constant_.find(bits); it != by_constant_.end()) return it->second;
  const auto reg = static_cast<std::int32_t>(nodes_.size());
  Node n{Node::Kind::constant};
  n.parametric = true;
  n.value = value;
  nodes_.push_back(n);
  by_constant_[bits] = reg;
  return reg;
}

std::int32_t TapeCompiler::emit(Op op, std::int32_t a, std::int32_t b) {
  const Node& na = nodes_[static_cast<std::size_t>(a)];
  const bool binary = is_binary(op);
  if (na.kind == Node::Kind::constant &&
      (!binary || nodes_[static_cast<std::size_t>(b)].kind == Node::Kind::constant)) {
    return constant(fold(op, na.value, binary ? nodes_[static_cast<std::size_t>(b)].value : 0.0));
  }
  if (!binary) b = -1;
  const auto key = std::make_tuple(op, a, b);
  if (const auto it = by_instruction_.find(key); it != by_instruction_.end()) return it->second;
  const auto reg = static_cast<std::int32_t>(nodes_.size());
  Node n{Node::Kind::instruction};
  n.parametric = na.parametric && (b < 0 || nodes_[static_cast<std::size_t>(b)].parametric);
  n.op = op;
  n.a = a;
  n.b = b;
  nodes_.push_back(n);
  by_instruction_[key] = reg;
  return reg;
}

std::int32_t TapeCompiler::power(std::int32_t base, long n) {
  // Binary powering: x^5 = (x*x)*(x*x)*x; the squares are shared with x^2, x^4 elsewhere.
  if (n == 1) return base;
  const std::int32_t half = power(base, n / 2);
  const std::int32_t square = emit(Op::mul, half, half);
  return n % 2 == 0 ? square : emit(Op::mul, square, base);
}

TapeCompiler::OrderKey TapeCompiler::order_key(const ex& e) {
  // The hash is blind to signs: GiNaC writes a factor as a - b or, in another term order, as
  // b - a with the sign moved elsewhere (to a coefficient, or into another factor), and both
  // must sort alike.
  if (const auto it = order_keys_.find(e); it != order_keys_.end()) return it->second;
  auto mix = [](std::uint64_t h, std::uint64_t v) { return h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)); };
  auto text_hash = [](const std::string& t) { return static_cast<std::uint64_t>(std::hash<std::string>{}(t)); };
  OrderKey key{0, 0};
  if (GiNaC::is_exactly_a<numeric>(e)) {
    key.hash = mix(1, text_hash(text_of(GiNaC::abs(GiNaC::ex_to<numeric>(e)))));
  } else if (GiNaC::is_a<GiNaC::constant>(e)) {
    key.hash = mix(1, text_hash(text_of(e)));
  } else if (GiNaC::is_a<GiNaC::symbol>(e)) {
    key.dependence = dependence(by_expression_.at(e).reg);
    key.hash = mix(2, text_hash(GiNaC::ex_to<GiNaC::symbol>(e).get_name()));
  } else {
    std::vector<std::uint64_t> children;
    for (std::size_t i = 0; i < e.nops(); ++i) {
      // A product's coefficient -1 is there or not as GiNaC moved the sign: leave it out.
      const bool unit = GiNaC::is_exactly_a<GiNaC::mul>(e) && GiNaC::is_exactly_a<numeric>(e.op(i)) &&
                        GiNaC::abs(GiNaC::ex_to<numeric>(e.op(i))).is_equal(1);
      const OrderKey child = order_key(e.op(i));
      key.dependence = std::max(key.dependence, child.dependence);
      if (!unit) children.push_back(child.hash);
    }
    if (GiNaC::is_exactly_a<GiNaC::add>(e) || GiNaC::is_exactly_a<GiNaC::mul>(e)) {
      std::sort(children.begin(), children.end());  // they commute
    }
    if (GiNaC::is_exactly_a<GiNaC::mul>(e) && children.size() == 1) {
      key.hash = children[0];  // -x is x
    } else {
      key.hash = GiNaC::is_a<GiNaC::function>(e) ? mix(4, text_hash(GiNaC::ex_to<GiNaC::function>(e).get_name()))
                                                 : mix(5, text_hash(GiNaC::ex_to<GiNaC::basic>(e).class_name()));
      for (const std::uint64_t c : children) key.hash = mix(key.hash, c);
    }
  }
  order_keys_[e] = key;
  return key;
}

std::vector<ex> TapeCompiler::ordered_operands(const ex& e) {
  std::vector<std::pair<OrderKey, ex>> keyed;
  for (std::size_t i = 0; i < e.nops(); ++i) keyed.emplace_back(order_key(e.op(i)), e.op(i));
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.dependence, a.first.hash) < std::tie(b.first.dependence, b.first.hash);
  });
  std::vector<ex> out;
  for (auto& k : keyed) out.push_back(k.second);
  return out;
}

Value TapeCompiler::compile(const ex& e, const std::string& key) {
  key_ = &key;
  return node(e);
}

std::int32_t TapeCompiler::materialize(Value v) { return v.negated ? emit(Op::neg, v.reg) : v.reg; }

Value TapeCompiler::node(const ex& e) {
  if (const auto it = by_expression_.find(e); it != by_expression_.end()) return it->second;
  Value v;
  if (GiNaC::is_exactly_a<numeric>(e)) {
    if (!is_real_number(e)) {
      throw InputError(*key_, "a constant part is the complex number " + text_of(e) +
                                  " (a square root or logarithm of a negative constant?); rewrite the equation");
    }
    const double value = GiNaC::ex_to<numeric>(e).to_double();
    v = {constant(std::fabs(value)), value < 0};
  } else if (GiNaC::is_a<GiNaC::constant>(e)) {
    v = {constant(GiNaC::ex_to<numeric>(e.evalf()).to_double()), false};
  } else if (GiNaC::is_exactly_a<GiNaC::add>(e)) {
    v = compile_add(e);
  } else if (GiNaC::is_exactly_a<GiNaC::mul>(e)) {
    v = compile_mul(e);
  } else if (GiNaC::is_exactly_a<GiNaC::power>(e)) {
    v = compile_power(e);
  } else if (GiNaC::is_a<GiNaC::function>(e)) {
    v = compile_function(e);
  } else {
    throw InputError(*key_,
                     "cannot compile '" + text_of(e) + "' (not a number, symbol, sum, product, power or function)");
  }
  by_expression_[e] = v;
  return v;
}

Value TapeCompiler::compile_add(const ex& e) {
  // ±(t1 ± t2 ± t3 ...) in the terms' sign-blind order, the first term's sign taken out: a sum
  // and its negation compile to one register, a - b and b - a alike, whichever GiNaC wrote.
  std::int32_t sum = -1;
  bool first_negative = false;
  for (const ex& t : ordered_operands(e)) {
    const auto [c, rest] = split_coefficient(t);
    if (!c.is_real()) node(c);  // refuses the complex number
    const double magnitude = std::fabs(c.to_double());
    Value term{constant(magnitude), false};
    if (!rest.is_equal(1)) {
      term = node(rest);
      if (magnitude != 1.0) term.reg = emit(Op::mul, constant(magnitude), term.reg);
    }
    const bool negative = c.is_negative() != term.negated;
    if (sum < 0) {
      sum = term.reg;
      first_negative = negative;
    } else {
      sum = emit(negative == first_negative ? Op::add : Op::sub, sum, term.reg);
    }
  }
  return {sum, first_negative};
}

Value TapeCompiler::compile_mul(const ex& e) {
  // ±|c| * (factors with a non-negative power) / (factors with a negative power); constant
  // factors multiplied first, so that they fold into one, then those on parameters alone, so
  // that their product falls to the parameter stage.
  const auto [c, rest] = split_coefficient(e);
  if (!c.is_real()) node(c);  // refuses the complex number
  bool negated = c.is_negative();
  std::vector<std::int32_t> over, under;
  if (const double magnitude = std::fabs(c.to_double()); magnitude != 1.0) over.push_back(constant(magnitude));
  const std::vector<ex> factors =
      GiNaC::is_exactly_a<GiNaC::mul>(rest) ? ordered_operands(rest) : std::vector<ex>{rest};
  for (const ex& f : factors) {
    const bool below =
        GiNaC::is_exactly_a<GiNaC::power>(f) && is_real_number(f.op(1)) && GiNaC::ex_to<numeric>(f.op(1)).is_negative();
    const Value v = node(below ? GiNaC::pow(f.op(0), -f.op(1)) : f);
    negated = negated != v.negated;
    (below ? under : over).push_back(v.reg);
  }
  auto product = [this](std::vector<std::int32_t>& regs) {
    std::stable_sort(regs.begin(), regs.end(),
                     [this](std::int32_t x, std::int32_t y) { return dependence(x) < dependence(y); });
    std::int32_t p = -1;
    for (const std::int32_t r : regs) p = p < 0 ? r : emit(Op::mul, p, r);
    return p;
  };
  const std::int32_t numerator = product(over), denominator = product(under);
  if (numerator < 0) return {emit(Op::recip, denominator), negated};
  return {denominator < 0 ? numerator : emit(Op::div, numerator, denominator), negated};
}

Value TapeCompiler::compile_power(const ex& e) {
  const ex& base = e.op(0);
  const ex& exponent = e.op(1);
  if (!is_real_number(exponent)) return {emit(Op::pow, materialize(node(base)), materialize(node(exponent))), false};
  const numeric q = GiNaC::ex_to<numeric>(exponent);
  const numeric max_multiplied = 64;  // beyond this, pow
  if (q.is_integer() && GiNaC::abs(q) <= max_multiplied && !q.is_zero()) {
    const long n = q.to_long();
    const Value b = node(base);  // (-b)^n = ±b^n
    const std::int32_t p = power(b.reg, std::abs(n));
    return {n > 0 ? p : emit(Op::recip, p), b.negated && n % 2 != 0};
  }
  const numeric twice = q * 2;
  if (twice.is_integer() && GiNaC::abs(twice) <= max_multiplied) {
    // x^(k/2) = x^((k-1)/2) * sqrt(x) for odd k
    const long k = twice.to_long();
    const std::int32_t b = materialize(node(base));
    std::int32_t p = emit(Op::sqrt, b);
    if (std::abs(k) > 1) p = emit(Op::mul, power(b, (std::abs(k) - 1) / 2), p);
    return {k > 0 ? p : emit(Op::recip, p), false};
  }
  return {emit(Op::pow, materialize(node(base)), constant(q.to_double())), false};
}

Value TapeCompiler::compile_function(const ex& e) {
  Op op{};
  if (!function_op(GiNaC::ex_to<GiNaC::function>(e), op)) {
    throw InputError(*key_, "cannot compile the function '" + function_name(GiNaC::ex_to<GiNaC::function>(e)) +
                                "' (in " + text_of(e) + ")");
  }
  if (e.nops() > 1) return {emit(op, materialize(node(e.op(0))), materialize(node(e.op(1)))), false};
  // A negated argument: odd functions take the sign out (sin(-a) = -sin(a)), even ones drop it.
  const Value a = node(e.op(0));
  const bool odd = op == Op::sin || op == Op::tan || op == Op::asin || op == Op::atan || op == Op::sinh ||
                   op == Op::tanh || op == Op::sign;
  const bool even = op == Op::cos || op == Op::cosh || op == Op::abs;
  if (a.negated && (odd || even)) return {emit(op, a.reg), odd};
  return {emit(op, materialize(a)), false};
}

Program TapeCompiler::program(std::vector<Output> outputs) const {
  // The registers the outputs need, from the last instruction back to the first.
  std::vector<char> needed(nodes_.size(), 0);
  for (const Output& o : outputs) needed[static_cast<std::size_t>(o.reg)] = 1;
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    const Node& n = nodes_[i];
    if (!needed[i] || n.kind != Node::Kind::instruction || n.parametric) continue;
    needed[static_cast<std::size_t>(n.a)] = 1;
    if (n.b >= 0) needed[static_cast<std::size_t>(n.b)] = 1;
  }
  Program p;
  p.outputs = std::move(outputs);
  std::map<std::int32_t, std::size_t> sin_of, cos_of;  // operand register → index in p.code
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    if (!needed[i] || n.parametric) continue;
    const auto reg = static_cast<std::int32_t>(i);
    if (n.kind == Node::Kind::input) p.loads.push_back(reg);
    if (n.kind != Node::Kind::instruction) continue;
    if (n.op == Op::sin) sin_of[n.a] = p.code.size();
    if (n.op == Op::cos) cos_of[n.a] = p.code.size();
    p.code.push_back({n.op, reg, n.a, n.b});
  }
  // A sin and a cos of one register: one sincos where the first of them stood.
  std::vector<char> drop(p.code.size(), 0);
  for (const auto& [operand, s] : sin_of) {
    const auto c = cos_of.find(operand);
    if (c == cos_of.end()) continue;
    const std::size_t first = std::min(s, c->second);
    const std::int32_t sin_reg = p.code[s].dst, cos_reg = p.code[c->second].dst;
    drop[std::max(s, c->second)] = 1;
    p.code[first] = {Op::sincos, sin_reg, operand, cos_reg};
  }
  // An add, sub, mul or div whose result only one other of them reads: into that one, as a
  // fused op. Both stay plain double operations in the same order; a program computes the same
  // bits with or without.
  std::vector<int> uses(nodes_.size(), 0);
  std::vector<std::int32_t> producer(nodes_.size(), -1);
  for (std::size_t i = 0; i < p.code.size(); ++i) {
    if (drop[i]) continue;
    const Instruction& in = p.code[i];
    ++uses[static_cast<std::size_t>(in.a)];
    if (in.b >= 0 && in.op != Op::sincos) ++uses[static_cast<std::size_t>(in.b)];
    producer[static_cast<std::size_t>(in.dst)] = static_cast<std::int32_t>(i);
  }
  for (const Output& o : p.outputs) ++uses[static_cast<std::size_t>(o.reg)];
  auto fusible = [&](std::int32_t reg) {
    const std::int32_t j = producer[static_cast<std::size_t>(reg)];
    return j >= 0 && uses[static_cast<std::size_t>(reg)] == 1 && is_arithmetic(p.code[static_cast<std::size_t>(j)].op)
               ? j
               : -1;
  };
  for (std::size_t i = 0; i < p.code.size(); ++i) {
    Instruction& outer = p.code[i];
    if (drop[i] || !is_arithmetic(outer.op)) continue;
    const std::int32_t left = fusible(outer.a), right = left < 0 ? fusible(outer.b) : -1;
    if (left < 0 && right < 0) continue;
    const auto j = static_cast<std::size_t>(left >= 0 ? left : right);
    const Instruction& inner = p.code[j];
    outer = {fused(inner.op, outer.op, left >= 0), outer.dst, inner.a, inner.b, left >= 0 ? outer.b : outer.a};
    drop[j] = 1;
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p.code.size(); ++i) {
    if (!drop[i]) p.code[kept++] = p.code[i];
  }
  p.code.resize(kept);
  return p;
}

ParameterStage TapeCompiler::parameter_stage() const {
  ParameterStage stage;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    const auto reg = static_cast<std::int32_t>(i);
    if (n.kind == Node::Kind::constant) stage.constants.push_back({reg, n.value});
    if (n.kind == Node::Kind::instruction && n.parametric) stage.code.push_back({n.op, reg, n.a, n.b});
  }
  return stage;
}

}  // namespace mpc::expression_detail
