#pragma once
// What the linear and the nonlinear user models share: names, units, operating points and
// finiteness checks with errors naming the session key.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "mpc/model/user_model.hpp"

namespace mpc::user_model_detail {

/// Throws InputError(where, "entry (i, j) is nan; ...") for the first non-finite entry.
void require_finite(const Eigen::MatrixXd& m, const std::string& where);
/// `given` when it has n names (each a valid, distinct identifier), numbered prefix0.. when
/// empty; otherwise InputError(where) saying how many were expected.
std::vector<std::string> names_or_numbered(const std::vector<std::string>& given, int n, const char* prefix,
                                           const std::string& where, const char* what);
/// The units of the signals, or n blanks when none are given.
std::vector<std::string> units_or_blank(const std::vector<SignalInfo>& signals, int n);
/// The n values of an operating point entry (zeros when empty), finite.
Eigen::VectorXd operating_vector(const std::vector<double>& given, int n, const std::string& where,
                                 const std::vector<std::string>& names, const char* what);

}  // namespace mpc::user_model_detail
