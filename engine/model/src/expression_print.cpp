// GiNaC expressions → text in the equations' own syntax, so a derivative shown in a model panel
// can be copied back into a session: pi for GiNaC's Pi, min/max/abs/sign for our functions,
// exact decimals for GiNaC's rationals where they terminate (39/125 → 0.312), divisions for
// negative powers (x*y^(-1) → x/y) and the fewest parentheses that parse back to the same tree.
#include <algorithm>
#include <sstream>
#include <tuple>

#include "expression_symbolic.hpp"

// GCC 12 reports false -Wrestrict positives inside std::string's inlined copies at -O2/-O3
// (GCC bug 105329, fixed in GCC 13): here "0." + std::string.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ < 13
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

namespace mpc::expression_detail {

namespace {

using GiNaC::ex;
using GiNaC::numeric;

/// How tightly a printed piece binds: it needs parentheses where a tighter one is expected.
enum Precedence { kSum = 1, kProduct = 2, kPower = 3, kAtom = 4 };

struct Piece {
  std::string text;
  int precedence;
};

std::string integer_text(const numeric& n) {
  std::ostringstream out;
  out << n;
  return out.str();
}

/// |n| for an integer n as digits and the decimal text of digits * 10^-scale.
std::string decimal_text(std::string digits, long scale) {
  while (digits.size() > 1 && digits.back() == '0') {
    digits.pop_back();
    --scale;
  }
  const long length = static_cast<long>(digits.size());
  const long exponent = length - 1 - scale;  // of the leading digit
  if (exponent < -5 || exponent > 15) {
    std::string mantissa = digits.substr(0, 1) + (length > 1 ? "." + digits.substr(1) : "");
    return mantissa + "e" + std::to_string(exponent);
  }
  if (scale <= 0) return digits + std::string(static_cast<std::size_t>(-scale), '0');
  if (scale >= length) return "0." + std::string(static_cast<std::size_t>(scale - length), '0') + digits;
  return digits.substr(0, static_cast<std::size_t>(length - scale)) + "." +
         digits.substr(static_cast<std::size_t>(length - scale));
}

/// A positive rational as a terminating decimal, or "" when its denominator has a prime factor
/// other than 2 and 5.
std::string terminating_decimal(const numeric& r) {
  numeric q = r.denom();
  long twos = 0, fives = 0;
  while (GiNaC::irem(q, 2).is_zero()) {
    q = GiNaC::iquo(q, 2);
    ++twos;
  }
  while (GiNaC::irem(q, 5).is_zero()) {
    q = GiNaC::iquo(q, 5);
    ++fives;
  }
  if (!q.is_equal(1)) return "";
  const long scale = std::max(twos, fives);
  const numeric scaled = r * numeric(10).power(numeric(scale));  // an integer
  return decimal_text(integer_text(scaled), scale);
}

bool is_negative_number(const ex& e) {
  return GiNaC::is_exactly_a<numeric>(e) && e.info(GiNaC::info_flags::real) && GiNaC::ex_to<numeric>(e).is_negative();
}

Piece print(const ex& e);

std::string wrapped(const Piece& p, int precedence) { return p.precedence < precedence ? "(" + p.text + ")" : p.text; }

/// The items joined by `separator`.
std::string joined(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const auto& s : items) {
    if (!out.empty()) out.append(separator);
    out.append(s);
  }
  return out;
}

Piece print_number(const numeric& n) {
  if (!n.is_real()) return {"(" + integer_text(n) + ")", kAtom};
  if (n.is_negative()) return {"-" + print_number(-n).text, kProduct};
  if (n.is_integer()) return {integer_text(n), kAtom};
  if (n.is_rational()) {
    const std::string decimal = terminating_decimal(n);
    if (!decimal.empty()) return {decimal, kAtom};
    return {integer_text(n.numer()) + "/" + integer_text(n.denom()), kProduct};
  }
  return {integer_text(n), kAtom};  // a floating-point number
}

/// A sum, its terms in alphabetical order and a number last. GiNaC writes a factor a - b or,
/// elsewhere, -(b - a), following its term order; with `may_negate` a sum whose first term
/// would be negative is printed negated and *negated set, so both read "a - b".
Piece print_sum(const ex& e, bool may_negate, bool* negated) {
  struct Term {
    bool number;
    std::string text;  ///< without its sign
    bool negative;
  };
  std::vector<Term> terms;
  for (std::size_t i = 0; i < e.nops(); ++i) {
    std::string text = print(e.op(i)).text;
    const bool negative = !text.empty() && text[0] == '-';
    if (negative) text.erase(0, 1);
    terms.push_back({GiNaC::is_exactly_a<numeric>(e.op(i)), text, negative});
  }
  std::sort(terms.begin(), terms.end(),
            [](const Term& a, const Term& b) { return std::tie(a.number, a.text) < std::tie(b.number, b.text); });
  if (may_negate && terms[0].negative) {
    for (Term& t : terms) t.negative = !t.negative;
    *negated = true;
  }
  // A positive term first: "b - a", not "-a + b".
  const auto positive = std::find_if(terms.begin(), terms.end(), [](const Term& t) { return !t.negative; });
  if (positive != terms.end()) std::rotate(terms.begin(), positive, positive + 1);
  std::string text;
  for (const Term& t : terms) {
    if (text.empty()) {
      text.append(t.negative ? "-" : "");
    } else {
      text.append(t.negative ? " - " : " + ");
    }
    text.append(t.text);
  }
  return {text, kSum};
}

/// A factor of a product; a sum (or a sum to an integer power) in its canonical sign, flipping
/// *negative when that changed the factor's sign.
Piece print_factor(const ex& f, bool* negative) {
  bool negated = false;
  if (GiNaC::is_exactly_a<GiNaC::add>(f)) {
    const Piece p = print_sum(f, true, &negated);
    if (negated) *negative = !*negative;
    return p;
  }
  if (GiNaC::is_exactly_a<GiNaC::power>(f) && GiNaC::is_exactly_a<GiNaC::add>(f.op(0)) &&
      f.op(1).info(GiNaC::info_flags::posint)) {
    const Piece base = print_sum(f.op(0), true, &negated);
    if (negated && GiNaC::ex_to<numeric>(f.op(1)).is_odd()) *negative = !*negative;
    return {wrapped(base, kAtom) + "^" + print(f.op(1)).text, kPower};
  }
  return print(f);
}

/// c times the factors: the coefficient, then the factors over the ones with a negative
/// exponent, each side in alphabetical order: "-2*a*b/(c*d^2)".
Piece print_product(const numeric& c, const std::vector<ex>& factors) {
  bool negative = c.is_real() && c.is_negative();
  const numeric magnitude = negative ? numeric(-c) : c;
  std::vector<std::string> over;
  std::vector<Piece> under;
  for (const ex& f : factors) {
    if (GiNaC::is_exactly_a<GiNaC::power>(f) && is_negative_number(f.op(1))) {
      under.push_back(print_factor(GiNaC::pow(f.op(0), -f.op(1)), &negative));
    } else {
      over.push_back(wrapped(print_factor(f, &negative), kProduct));
    }
  }
  std::sort(over.begin(), over.end());
  std::sort(under.begin(), under.end(), [](const Piece& a, const Piece& b) { return a.text < b.text; });
  if (magnitude.is_rational() && !magnitude.is_integer() && terminating_decimal(magnitude).empty()) {
    if (!magnitude.numer().is_equal(1)) over.insert(over.begin(), integer_text(magnitude.numer()));
    under.insert(under.begin(), {integer_text(magnitude.denom()), kAtom});
  } else if (!magnitude.is_equal(1)) {
    over.insert(over.begin(), print_number(magnitude).text);
  }
  std::string text = negative ? "-" : "";
  text.append(over.empty() ? "1" : joined(over, "*"));
  if (under.size() == 1) {
    text.append("/").append(wrapped(under[0], kPower));
  } else if (!under.empty()) {
    std::vector<std::string> parts;
    for (const Piece& p : under) parts.push_back(wrapped(p, kProduct));
    text.append("/(").append(joined(parts, "*")).append(")");
  }
  return {text, kProduct};
}

Piece print_mul(const ex& e) {
  numeric c = 1;
  std::vector<ex> factors;
  for (std::size_t i = 0; i < e.nops(); ++i) {
    if (GiNaC::is_exactly_a<numeric>(e.op(i))) {
      c *= GiNaC::ex_to<numeric>(e.op(i));
    } else {
      factors.push_back(e.op(i));
    }
  }
  return print_product(c, factors);
}

Piece print_power(const ex& e) {
  const ex& base = e.op(0);
  const ex& exponent = e.op(1);
  if (is_negative_number(exponent)) return print_product(1, {e});
  if (exponent.is_equal(GiNaC::numeric(1, 2))) return {"sqrt(" + print(base).text + ")", kAtom};
  return {wrapped(print(base), kAtom) + "^" + wrapped(print(exponent), kAtom), kPower};
}

Piece print(const ex& e) {
  if (GiNaC::is_exactly_a<numeric>(e)) return print_number(GiNaC::ex_to<numeric>(e));
  if (GiNaC::is_a<GiNaC::symbol>(e)) return {GiNaC::ex_to<GiNaC::symbol>(e).get_name(), kAtom};
  if (GiNaC::is_a<GiNaC::constant>(e))
    return {e.is_equal(GiNaC::Pi) ? "pi" : integer_text(GiNaC::ex_to<numeric>(e.evalf())), kAtom};
  if (GiNaC::is_exactly_a<GiNaC::add>(e)) return print_sum(e, false, nullptr);
  if (GiNaC::is_exactly_a<GiNaC::mul>(e)) return print_mul(e);
  if (GiNaC::is_exactly_a<GiNaC::power>(e)) return print_power(e);
  if (GiNaC::is_a<GiNaC::function>(e)) {
    std::vector<std::string> args;
    for (std::size_t i = 0; i < e.nops(); ++i) args.push_back(print(e.op(i)).text);
    return {function_name(GiNaC::ex_to<GiNaC::function>(e)) + "(" + joined(args, ", ") + ")", kAtom};
  }
  std::ostringstream out;
  out << e;
  return {"(" + out.str() + ")", kAtom};
}

}  // namespace

std::string to_text(const GiNaC::ex& e) { return print(e).text; }

}  // namespace mpc::expression_detail
