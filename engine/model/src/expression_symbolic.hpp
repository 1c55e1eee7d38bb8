#pragma once
// The symbolic side of CompiledModelEquations (private to the model room): the functions
// equations may call, the symbols of a scope, the parser (text → GiNaC expression), the printer
// (GiNaC expression → text) and the tape compiler (GiNaC expressions → Tape).
//
// GiNaC keeps global state (unsynchronised reference counts on shared expressions, the function
// registry), so every GiNaC object is created and destroyed while ginac_mutex() is held.
#include <ginac/ginac.h>

#include <cstdint>
#include <map>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "expression_tape.hpp"
#include "mpc/model/expression.hpp"

namespace mpc::expression_detail {

/// Held around every use of GiNaC.
std::mutex& ginac_mutex();

// ---- Functions (expression_functions.cpp) ----------------------------------------------------

/// A function equations may call.
struct FunctionInfo {
  std::string_view name;
  int arity;
  std::string_view usage;  ///< "atan2(y, x)"
  Op op;                   ///< the tape instruction (sqrt and pow become GiNaC powers)
};

/// Every function, in the order help text lists them.
std::span<const FunctionInfo> function_table();
/// The function called `name`, or nullptr.
const FunctionInfo* find_function(std::string_view name);
/// The GiNaC expression for a call of `f` with arity(f) arguments.
GiNaC::ex make_call(const FunctionInfo& f, const GiNaC::exvector& args);
/// The tape instruction for a GiNaC function an expression holds; false for one equations
/// cannot write (none arises from differentiating the ones they can).
bool function_op(const GiNaC::function& f, Op& op);
/// The name an equation writes for a GiNaC function (min, not GiNaC's internal name).
std::string function_name(const GiNaC::function& f);

// ---- Symbols (expression_parse.cpp) ------------------------------------------------------

/// The symbols of a scope: x, u, p in order, each a GiNaC real symbol.
struct Symbols {
  enum class Kind { state, input, parameter };
  std::vector<GiNaC::ex> all;        ///< x..., u..., p...
  std::map<std::string, int> index;  ///< name → position in all
  std::vector<Kind> kinds;           ///< per position
  std::vector<std::string> names;    ///< per position
  std::string listing;               ///< "states x, v; inputs F; parameters m; constants pi"
};

/// Checks the names (identifiers, each once, none a function or constant) and makes the
/// symbols. Throws InputError("<key>.states" / ".inputs" / ".parameters").
Symbols make_symbols(const ExpressionScope& scope);

/// Parses one right-hand side. Throws InputError(eq.key, ...) for a syntax error, an unknown
/// name or function, a wrong argument count or a constant GiNaC cannot evaluate (1/0).
GiNaC::ex parse_equation(const EquationText& eq, const Symbols& symbols);

// ---- Text (expression_print.cpp) ---------------------------------------------------------

/// `e` in the equations' syntax, so that it parses back: "cos(theta)", "-2*x/(1 + x^2)^2".
std::string to_text(const GiNaC::ex& e);

// ---- Tape (expression_compile.cpp) -------------------------------------------------------

/// A value on the tape: register reg holds it, or its negation when `negated`. Signs travel
/// with values (a - b and -(b - a) are one register), so no instruction merely negates.
struct Value {
  std::int32_t reg = -1;
  bool negated = false;
};

/// Compiles expressions into one tape: every distinct subexpression (by GiNaC's structural
/// comparison) and every distinct instruction (by op and operands) once, constants folded.
class TapeCompiler {
 public:
  /// `symbols.all` become the input registers 0 .. all.size() - 1.
  explicit TapeCompiler(const Symbols& symbols);
  /// Where the value of `e` is. Throws InputError(key, ...) for what the tape cannot evaluate
  /// (a complex or infinite constant).
  Value compile(const GiNaC::ex& e, const std::string& key);
  /// The program computing `outputs` (registers from compile()): the instructions they need
  /// that depend on x or u (the parameter stage computes the rest), a sin and a cos of one
  /// register fused into a sincos, an add, sub, mul or div read by one other fused into it.
  Program program(std::vector<Output> outputs) const;
  /// The constants and every instruction that depends on p alone.
  ParameterStage parameter_stage() const;
  int registers() const { return static_cast<int>(nodes_.size()); }
  /// Instructions so far (inputs and constants not counted).
  int length() const;

 private:
  struct Node {
    enum class Kind { input, constant, instruction } kind;
    bool parametric = false;  ///< a constant, a parameter or computed from them alone
    Op op = Op::add;
    std::int32_t a = -1, b = -1;
    double value = 0.0;
  };

  /// How a value depends on the inputs: 0 constant, 1 on parameters alone, 2 on x or u.
  int dependence(std::int32_t reg) const;
  Value node(const GiNaC::ex& e);
  std::int32_t materialize(Value v);  ///< a register holding v itself
  std::int32_t constant(double value);
  std::int32_t emit(Op op, std::int32_t a, std::int32_t b = -1);
  std::int32_t power(std::int32_t base, long n);  // base^n, n >= 1, by multiplication
  Value compile_add(const GiNaC::ex& e);
  Value compile_mul(const GiNaC::ex& e);
  Value compile_power(const GiNaC::ex& e);
  Value compile_function(const GiNaC::ex& e);
  /// The operands of a sum or product, constants first, then those on parameters alone (so
  /// their partial sums and products fall to the parameter stage), then the rest; within each,
  /// by a hash of the structure blind to signs, not in GiNaC's order (which follows its
  /// symbols' creation serials and type hashes, so it changes between compilations and
  /// processes): a model's tape computes the same bits in every process and compilation.
  std::vector<GiNaC::ex> ordered_operands(const GiNaC::ex& e);
  struct OrderKey {
    int dependence;
    std::uint64_t hash;
  };
  OrderKey order_key(const GiNaC::ex& e);

  std::vector<Node> nodes_;
  std::map<GiNaC::ex, Value, GiNaC::ex_is_less> by_expression_;
  std::map<std::tuple<Op, std::int32_t, std::int32_t>, std::int32_t> by_instruction_;
  std::map<std::uint64_t, std::int32_t> by_constant_;  ///< by the double's bits
  std::map<GiNaC::ex, OrderKey, GiNaC::ex_is_less> order_keys_;
  const std::string* key_ = nullptr;  ///< the equation being compiled (for errors)
};

}  // namespace mpc::expression_detail
