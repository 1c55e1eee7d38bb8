#include "mpc/model/matrix_file.hpp"
#include "mpc/common/error.hpp"
namespace mpc {
Eigen::MatrixXd read_matrix_file(const std::string& , const std::string& where) { throw InputError(where, "stub"); }
std::map<std::string, Eigen::MatrixXd> read_mat_file(const std::string& , const std::string& where) { throw InputError(where, "stub"); }
}
#include "mpc/model/user_model.hpp"
namespace mpc {
std::shared_ptr<const RobotModel> make_nonlinear_model(const NonlinearModelSpec&, const std::string&) { throw InputError("model", "stub"); }
}
