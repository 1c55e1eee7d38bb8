// Linear models' optional outputs y = C x + D u: sizes checked with messages that name the field,
// carried through discretization, and LinearModel::validate.
#include <catch2/catch.hpp>

#include "mpc/common/error.hpp"
#include "mpc/model/linear_model.hpp"

using namespace mpc;

namespace {

/// Two states, one input, no outputs.
ContinuousModel two_state_model() {
  ContinuousModel m;
  m.A = Eigen::MatrixXd(2, 2);
  m.A << 0, 1, -2, -0.5;
  m.B = Eigen::MatrixXd(2, 1);
  m.B << 0, 1;
  return m;
}

/// where() and message of the InputError discretize_zoh(m) throws ("" if none).
std::pair<std::string, std::string> zoh_error(const ContinuousModel& m) {
  try {
    discretize_zoh(m, 0.1);
  } catch (const InputError& e) {
    return {e.where(), e.what()};
  }
  return {"", ""};
}

}  // namespace

TEST_CASE("a model without outputs stays without outputs", "[model][outputs]") {
  const LinearModel d = discretize_zoh(two_state_model(), 0.1);
  CHECK(d.ny() == 0);
  CHECK(d.C.size() == 0);
  CHECK(d.D.size() == 0);
  CHECK(d.output_names.empty());
  d.validate();
}

TEST_CASE("outputs are carried through discretization; an empty D is zero", "[model][outputs]") {
  ContinuousModel m = two_state_model();
  m.C = Eigen::MatrixXd(1, 2);
  m.C << 1, 0;
  LinearModel d = discretize_zoh(m, 0.1);
  CHECK(d.ny() == 1);
  CHECK(d.C == m.C);
  CHECK(d.D == Eigen::MatrixXd::Zero(1, 1));
  CHECK(d.output_names == std::vector<std::string>{"y0"});
  d.validate();
  m.D = Eigen::MatrixXd::Constant(1, 1, 0.5);
  m.output_names = {"position"};
  d = discretize_euler(m, 0.1);
  CHECK(d.D(0, 0) == 0.5);
  CHECK(d.output_names == std::vector<std::string>{"position"});
}

TEST_CASE("wrong output sizes name the field and the expected size", "[model][outputs][bad-input]") {
  ContinuousModel m = two_state_model();
  m.C = Eigen::MatrixXd::Ones(1, 3);
  CHECK(zoh_error(m) ==
        std::pair<std::string, std::string>{"model.C", "model.C: expected 2 columns (one per state), got 3"});
  m.C = Eigen::MatrixXd::Ones(2, 2);
  m.D = Eigen::MatrixXd::Ones(1, 1);
  CHECK(zoh_error(m).second == "model.D: expected 2 rows (one per output, as C), got 1");
  m.D = Eigen::MatrixXd::Ones(2, 3);
  CHECK(zoh_error(m).second == "model.D: expected 1 columns (one per input), got 3");
  m.D = Eigen::MatrixXd::Ones(2, 1);
  m.output_names = {"a"};
  CHECK(zoh_error(m).second == "model.output_names: expected 2 (one per output, as C's rows), got 1");
  m.output_names.clear();
  m.C(1, 1) = std::nan("");
  CHECK(zoh_error(m).first == "model.C");
  m.C = Eigen::MatrixXd();
  CHECK(zoh_error(m).second == "model.D: given without C: give C (outputs x states) too, or no D");
}

TEST_CASE("LinearModel::validate checks outputs and the hold offset", "[model][outputs][bad-input]") {
  LinearModel d = discretize_zoh(two_state_model(), 0.1);
  d.C = Eigen::MatrixXd::Ones(1, 2);
  d.output_names = {"y"};
  CHECK_THROWS_WITH(d.validate(),
                    "model.D: expected a 1x1 matrix (outputs x inputs; zeros without feedthrough), got none");
  d.D = Eigen::MatrixXd::Zero(1, 1);
  d.validate();
  d.output_names.clear();
  CHECK_THROWS_WITH(d.validate(), Catch::StartsWith("model.output_names: expected 1"));
  d.output_names = {"y"};
  d.hold_offset = Eigen::MatrixXd::Zero(1, 2);
  CHECK_THROWS_WITH(d.validate(), "model.hold_offset: expected 2x1 (states x inputs), got 1x2");
}
