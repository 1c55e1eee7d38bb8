// TEMPORARY STUB until the equation compiler lands
#include "mpc/common/error.hpp"
#include "mpc/model/user_model.hpp"
namespace mpc {
std::shared_ptr<const RobotModel> make_nonlinear_model(const NonlinearModelSpec&, const std::string&) {
  throw InputError("model", "stub");
}
}  // namespace mpc
