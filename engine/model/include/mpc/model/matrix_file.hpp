#pragma once
// TEMPORARY STUB
#include <Eigen/Dense>
#include <map>
#include <string>
namespace mpc {
Eigen::MatrixXd read_matrix_file(const std::string& path, const std::string& where);
std::map<std::string, Eigen::MatrixXd> read_mat_file(const std::string& path, const std::string& where);
}
