// Model equations as text → GiNaC expressions: the scope's symbols, a tokenizer and a
// recursive-descent parser whose errors say where (line, column, the token, a caret under it)
// and what would fix them.
//
// GiNaC has a parser of its own, but it reports every error at column 0, reads x^-2*y as
// x^(-2*y), refuses 2^3^2 and reads decimals as floating-point numbers; this one reads
// decimals exactly (0.312 is 39/125), so 2*0.5 is 1 and x^0.5 is sqrt(x) before differentiating.
//
//   sum     = product { ("+" | "-") product }
//   product = unary { ("*" | "/") unary }
//   unary   = ("-" | "+") unary | power
//   power   = primary [ ("^" | "**") unary ]          (right-associative, binds tighter than unary -)
//   primary = number | name | name "(" [ sum { "," sum } ] ")" | "(" sum ")"
#include <algorithm>
#include <cctype>

#include "expression_symbolic.hpp"
#include "mpc/common/error.hpp"

namespace mpc::expression_detail {

namespace {

using GiNaC::ex;

bool is_name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

bool is_identifier(const std::string& s) {
  return !s.empty() && is_name_start(s[0]) && std::all_of(s.begin(), s.end(), is_name_char);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// Levenshtein distance, for "did you mean".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean 'theta'?)" for the closest candidate within two edits, else "".
std::string suggestion(std::string_view name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = 3;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    if (d < best_distance && d < name.size()) {
      best = c;
      best_distance = d;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

std::vector<std::string> function_names() {
  std::vector<std::string> names;
  for (const auto& f : function_table()) names.emplace_back(f.name);
  return names;
}

const char* kind_name(Symbols::Kind k) {
  switch (k) {
    case Symbols::Kind::state:
      return "a state";
    case Symbols::Kind::input:
      return "an input";
    case Symbols::Kind::parameter:
      return "a parameter";
  }
  return "";
}

struct Token {
  enum class Kind { end, number, name, op } kind = Kind::end;
  std::string text;        ///< as written ("**" for the power written the other way)
  std::size_t offset = 0;  ///< byte offset in the equation's text
};

class Parser {
 public:
  Parser(const EquationText& eq, const Symbols& symbols) : eq_(eq), symbols_(symbols) { tokenize(); }

  ex parse() {
    if (tokens_.front().kind == Token::Kind::end)
      fail(tokens_.front(), "the equation is empty: write its right-hand side");
    ex e = sum();
    const Token& t = peek();
    if (t.kind != Token::Kind::end) {
      if (t.text == ")") fail(t, "this ')' closes no '('");
      const Token& before = tokens_[pos_ - 1];
      const bool juxtaposed =
          (t.kind != Token::Kind::op || t.text == "(") && (before.kind != Token::Kind::op || before.text == ")");
      fail(t, std::string("expected an operator (+ - * / ^) or the end of the equation") +
                  (juxtaposed ? "; write a product with '*', e.g. 2*x" : ""));
    }
    return e;
  }

 private:
  // ---- Tokens ------------------------------------------------------------------------------

  void tokenize() {
    const std::string& s = eq_.text;
    std::size_t i = 0;
    while (i < s.size()) {
      const char c = s[i];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        ++i;
        continue;
      }
      const std::size_t start = i;
      Token::Kind kind = Token::Kind::op;
      if (is_name_start(c)) {
        while (i < s.size() && is_name_char(s[i])) ++i;
        kind = Token::Kind::name;
      } else if (is_digit(c) || (c == '.' && i + 1 < s.size() && is_digit(s[i + 1]))) {
        while (i < s.size() && is_digit(s[i])) ++i;
        if (i < s.size() && s[i] == '.') {
          ++i;
          while (i < s.size() && is_digit(s[i])) ++i;
        }
        // An exponent only when digits follow: "2e" is 2 then the name e.
        if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
          std::size_t j = i + 1;
          if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
          if (j < s.size() && is_digit(s[j])) {
            i = j;
            while (i < s.size() && is_digit(s[i])) ++i;
          }
        }
        kind = Token::Kind::number;
      } else if (c == '*' && i + 1 < s.size() && s[i + 1] == '*') {
        i += 2;
      } else if (std::string_view("+-*/^(),").find(c) != std::string_view::npos) {
        ++i;
      } else {
        // One whole UTF-8 character, for the message.
        ++i;
        while (i < s.size() && (static_cast<unsigned char>(s[i]) & 0xC0) == 0x80) ++i;
        Token bad{Token::Kind::op, s.substr(start, i - start), start};
        fail(bad, "unexpected character '" + bad.text + "'" +
                      (static_cast<unsigned char>(c) >= 0x80 ? "; names are ASCII letters, digits and '_'" : ""));
      }
      tokens_.push_back({kind, s.substr(start, i - start), start});
    }
    tokens_.push_back({Token::Kind::end, "", s.size()});
  }

  const Token& peek() const { return tokens_[pos_]; }
  const Token& next() { return tokens_[pos_++]; }
  bool peek_op(std::string_view op) const { return peek().kind == Token::Kind::op && peek().text == op; }

  /// "line 2, column 5" (1-based, in characters) for a token, "column 5" on a one-line text.
  std::string position(const Token& t, int* column_out = nullptr, std::size_t* line_start_out = nullptr) const {
    const std::string& s = eq_.text;
    int line = 1, column = 1;
    std::size_t line_start = 0;
    for (std::size_t i = 0; i < t.offset && i < s.size(); ++i) {
      if (s[i] == '\n') {
        ++line;
        column = 1;
        line_start = i + 1;
      } else if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) {
        ++column;
      }
    }
    if (column_out) *column_out = column;
    if (line_start_out) *line_start_out = line_start;
    const bool one_line = s.find('\n') == std::string::npos;
    return (one_line ? "" : "line " + std::to_string(line) + ", ") + "column " + std::to_string(column);
  }

  /// The line holding the token and a caret under it.
  std::string caret(const Token& t) const {
    int column = 1;
    std::size_t line_start = 0;
    position(t, &column, &line_start);
    std::string line = eq_.text.substr(line_start, eq_.text.find('\n', line_start) - line_start);
    std::replace(line.begin(), line.end(), '\t', ' ');
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return "\n  " + line + "\n  " + std::string(static_cast<std::size_t>(column - 1), ' ') + "^";
  }

  [[noreturn]] void fail(const Token& t, const std::string& what) const {
    const std::string near = t.kind == Token::Kind::end ? "the end" : "'" + t.text + "'";
    throw InputError(eq_.key, "syntax error at " + position(t) + " near " + near + ": " + what + caret(t));
  }

  /// A problem with a name (not its syntax): "<what> at column 5" then the caret line.
  [[noreturn]] void fail_name(const Token& t, const std::string& what, const std::string& rest) const {
    throw InputError(eq_.key, what + " at " + position(t) + rest + caret(t));
  }

  /// Runs a GiNaC operation; its evaluation errors (1/0, log(0)) become an InputError at t.
  template <class F>
  ex evaluate(const Token& t, F&& f) const {
    try {
      return f();
    } catch (const std::exception& e) {
      throw InputError(eq_.key, "cannot evaluate the '" + t.text + "' at " + position(t) + ": " + e.what() +
                                    " (a constant part divides by zero or leaves a function's domain)" + caret(t));
    }
  }

  // ---- Grammar -----------------------------------------------------------------------------

  ex sum() {
    ex e = product();
    while (peek_op("+") || peek_op("-")) {
      const Token& op = next();
      const ex rhs = product();
      e = evaluate(op, [&] { return op.text == "+" ? e + rhs : e - rhs; });
    }
    return e;
  }

  ex product() {
    ex e = unary();
    while (peek_op("*") || peek_op("/")) {
      const Token& op = next();
      const ex rhs = unary();
      e = evaluate(op, [&] { return op.text == "*" ? e * rhs : e / rhs; });
    }
    return e;
  }

  ex unary() {
    if (peek_op("-")) {
      next();
      return -unary();
    }
    if (peek_op("+")) {
      next();
      return unary();
    }
    return power();
  }

  ex power() {
    ex base = primary();
    if (peek_op("^") || peek_op("**")) {
      const Token& op = next();
      const ex exponent = unary();
      return evaluate(op, [&] { return GiNaC::pow(base, exponent); });
    }
    return base;
  }

  ex primary() {
    const Token& t = next();
    switch (t.kind) {
      case Token::Kind::number:
        return number(t);
      case Token::Kind::name:
        return peek_op("(") ? call(t) : name(t);
      case Token::Kind::op:
        if (t.text == "(") {
          ex e = sum();
          if (!peek_op(")")) fail(peek(), "expected ')' to close the '(' at " + position(t));
          next();
          return e;
        }
        break;
      case Token::Kind::end:
        break;
    }
    fail(t, "expected a number, a name or '('");
  }

  /// The exact value of a decimal: 0.312 → 39/125, 1e-3 → 1/1000.
  ex number(const Token& t) const {
    const std::size_t e = t.text.find_first_of("eE");
    std::string digits = t.text.substr(0, e);
    long scale = 0;  // value = digits * 10^scale
    if (const std::size_t dot = digits.find('.'); dot != std::string::npos) {
      scale = -static_cast<long>(digits.size() - dot - 1);
      digits.erase(dot, 1);
    }
    if (e != std::string::npos) {
      const std::string exponent = t.text.substr(e + 1);
      if (exponent.size() > 6) fail(t, "this number is out of range for a double");
      scale += std::stol(exponent);
    }
    if (scale > 400 || scale < -400) fail(t, "this number is out of range for a double");
    return GiNaC::numeric(digits.c_str()) * GiNaC::pow(GiNaC::numeric(10), GiNaC::numeric(scale));
  }

  ex name(const Token& t) const {
    const auto it = symbols_.index.find(t.text);
    if (it != symbols_.index.end()) return symbols_.all[static_cast<std::size_t>(it->second)];
    if (t.text == "pi") return GiNaC::Pi;
    if (const FunctionInfo* f = find_function(t.text)) {
      fail_name(t, "'" + t.text + "' is a function", ": call it as " + std::string(f->usage));
    }
    std::vector<std::string> candidates = symbols_.names;
    candidates.push_back("pi");
    fail_name(t, "unknown symbol '" + t.text + "'", suggestion(t.text, candidates) + "; in scope: " + symbols_.listing);
  }

  ex call(const Token& name) {
    const Token& open = next();  // '('
    GiNaC::exvector args;
    if (!peek_op(")")) {
      while (true) {
        args.push_back(sum());
        if (peek_op(",")) {
          next();
          continue;
        }
        if (peek_op(")")) break;
        fail(peek(), "expected ',' or ')' in the arguments of " + name.text + "(, opened at " + position(open) + ")");
      }
    }
    next();  // ')'
    const FunctionInfo* f = find_function(name.text);
    if (!f) {
      const auto it = symbols_.index.find(name.text);
      if (it != symbols_.index.end()) {
        fail_name(name,
                  "'" + name.text + "' is " + kind_name(symbols_.kinds[static_cast<std::size_t>(it->second)]) +
                      ", not a function",
                  "; write a product with '*', e.g. " + name.text + "*(...)");
      }
      if (name.text == "pi") fail_name(name, "'pi' is a constant, not a function", "; write pi*(...) for a product");
      fail_name(name, "unknown function '" + name.text + "'",
                suggestion(name.text, function_names()) + "; functions: " + join(function_names()));
    }
    if (static_cast<int>(args.size()) != f->arity) {
      fail_name(name,
                std::string(f->name) + " takes " + std::to_string(f->arity) +
                    (f->arity == 1 ? " argument" : " arguments") + ", got " + std::to_string(args.size()),
                ": " + std::string(f->usage));
    }
    return evaluate(name, [&] { return make_call(*f, args); });
  }

  const EquationText& eq_;
  const Symbols& symbols_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
};

}  // namespace

Symbols make_symbols(const ExpressionScope& scope) {
  Symbols s;
  const std::pair<const std::vector<std::string>*, Symbols::Kind> lists[] = {
      {&scope.states, Symbols::Kind::state},
      {&scope.inputs, Symbols::Kind::input},
      {&scope.parameters, Symbols::Kind::parameter},
  };
  const char* list_keys[] = {".states", ".inputs", ".parameters"};
  const char* list_names[] = {"states", "inputs", "parameters"};
  for (int l = 0; l < 3; ++l) {
    const std::string where = scope.key + list_keys[l];
    for (const std::string& name : *lists[l].first) {
      if (!is_identifier(name)) {
        throw InputError(where,
                         "'" + name + "' is not a name: use ASCII letters, digits and '_', not starting with a digit");
      }
      if (name == "pi") throw InputError(where, "'pi' is the constant pi; rename it");
      if (find_function(name)) throw InputError(where, "'" + name + "' is a function name; rename it");
      const auto it = s.index.find(name);
      if (it != s.index.end()) {
        throw InputError(where, "'" + name + "' is already " +
                                    kind_name(s.kinds[static_cast<std::size_t>(it->second)]) +
                                    "; a name may appear once across states, inputs and parameters");
      }
      s.index[name] = static_cast<int>(s.all.size());
      s.all.push_back(GiNaC::realsymbol(name));
      s.kinds.push_back(lists[l].second);
      s.names.push_back(name);
    }
    if (!lists[l].first->empty()) {
      s.listing += std::string(s.listing.empty() ? "" : "; ") + list_names[l] + " " + join(*lists[l].first);
    }
  }
  s.listing += std::string(s.listing.empty() ? "" : "; ") + "constant pi; functions " + join(function_names());
  return s;
}

GiNaC::ex parse_equation(const EquationText& eq, const Symbols& symbols) { return Parser(eq, symbols).parse(); }

}  // namespace mpc::expression_detail
