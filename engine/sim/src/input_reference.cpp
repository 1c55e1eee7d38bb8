// u_ref(t): the operating input, with the inputs reference.inputs sets (input_reference.hpp).
#include "input_reference.hpp"

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

struct InputSignal {
  int index = 0;
  double value = 0.0;                 ///< constant inputs
  std::unique_ptr<Reference> signal;  ///< others: a reference over the inputs (base = u_op)
};

class WithInputs final : public Reference {
 public:
  WithInputs(std::unique_ptr<Reference> states, Eigen::VectorXd u_op, std::vector<InputSignal> inputs)
      : states_(std::move(states)), u_op_(std::move(u_op)), inputs_(std::move(inputs)), scratch_(u_op_.size()) {}
  void state(double t, Eigen::Ref<Eigen::VectorXd> r) const override { states_->state(t, r); }
  /// Not thread-safe: one scratch vector per reference (each simulator owns its reference).
  void input(double t, Eigen::Ref<Eigen::VectorXd> u) const override {
    u = u_op_;
    for (const InputSignal& in : inputs_) {
      if (!in.signal) {
        u(in.index) = in.value;
        continue;
      }
      in.signal->state(t, scratch_);
      u(in.index) = scratch_(in.index);
    }
  }

 private:
  std::unique_ptr<Reference> states_;
  Eigen::VectorXd u_op_;
  std::vector<InputSignal> inputs_;
  mutable Eigen::VectorXd scratch_;
};

int input_index(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InputError("reference.inputs." + name, "unknown input '" + name + "'; the model's inputs: " + known);
}

/// The error of a signal's reference, renamed from reference.<key> to reference.inputs.<input>.<key>.
InputError renamed(const InputError& e, const std::string& input) {
  std::string where = e.where();
  if (where.rfind("reference", 0) == 0) where = "reference.inputs." + input + where.substr(9);
  std::string text = e.what();
  if (text.rfind(e.where() + ": ", 0) == 0) text = text.substr(e.where().size() + 2);
  return InputError(where, text);
}

}  // namespace

std::unique_ptr<Reference> with_input_reference(std::unique_ptr<Reference> states, const ReferenceConfig& c,
                                                const std::vector<std::string>& input_names,
                                                const Eigen::VectorXd& operating_input, const std::string& source_dir) {
  if (operating_input.size() != static_cast<Eigen::Index>(input_names.size()))
    throw InputError("reference.inputs", "the operating input has " + std::to_string(operating_input.size()) +
                                             " entries for " + std::to_string(input_names.size()) + " inputs");
  std::vector<InputSignal> inputs;
  for (const InputReference& in : c.inputs) {
    InputSignal s;
    s.index = input_index(input_names, in.input);
    s.value = in.value;
    if (!in.constant) {
      ReferenceConfig signal = in.signal;
      if (signal.state.empty() && signal.states.empty()) signal.state = in.input;
      if (signal.state != in.input && signal.states.empty())
        throw InputError("reference.inputs." + in.input + ".state",
                         "an input's reference drives that input; remove state or set it to " + in.input);
      signal.base.assign(operating_input.data(), operating_input.data() + operating_input.size());
      try {
        s.signal = make_state_reference(signal, input_names, source_dir);
      } catch (const InputError& e) {
        throw renamed(e, in.input);
      }
    }
    inputs.push_back(std::move(s));
  }
  return std::make_unique<WithInputs>(std::move(states), operating_input, std::move(inputs));
}

}  // namespace mpc
