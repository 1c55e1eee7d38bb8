#pragma once
// What the Kalman filters (kalman.cpp, ekf.cpp) share: size and definiteness checks that throw
// InputError naming the field, and the Joseph-form correction.
#include <Eigen/Dense>
#include <string>

#include "mpc/common/error.hpp"

namespace mpc::kalman_detail {

inline std::string dims(Eigen::Index r, Eigen::Index c) { return std::to_string(r) + " x " + std::to_string(c); }

inline void require_size(const Eigen::MatrixXd& M, Eigen::Index r, Eigen::Index c, const std::string& where) {
  if (M.rows() != r || M.cols() != c)
    throw InputError(where, "expected " + dims(r, c) + ", got " + dims(M.rows(), M.cols()));
  if (!M.allFinite()) throw InputError(where, "contains a non-finite entry");
}

inline void require_spd(const Eigen::MatrixXd& M, const std::string& where, bool semi) {
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + M.cwiseAbs().maxCoeff()))
    throw InputError(where, "must be symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
  const double lo = es.eigenvalues().minCoeff();
  if (semi ? lo < -1e-12 * (1.0 + M.cwiseAbs().maxCoeff()) : lo <= 0.0)
    throw InputError(where, std::string("must be symmetric positive ") + (semi ? "semi-definite" : "definite") +
                                ", smallest eigenvalue " + std::to_string(lo));
}

/// Joseph-form correction shared by the KF and EKF (eq. 32–33 with the stable covariance form):
///   S = H P Hᵀ + R, K = P Hᵀ S⁻¹, x += K ν, P = (I − K H) P (I − K H)ᵀ + K R Kᵀ, P ← (P + Pᵀ)/2.
/// S and its factor must already be computed (S_ and llt). No allocation.
inline void joseph_correct(Eigen::VectorXd& x, Eigen::MatrixXd& P, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R,
                           const Eigen::VectorXd& nu, const Eigen::LLT<Eigen::MatrixXd>& llt,
                           const Eigen::MatrixXd& PHt, Eigen::MatrixXd& Kt, Eigen::MatrixXd& K, Eigen::MatrixXd& IKH,
                           Eigen::MatrixXd& KR, Eigen::MatrixXd& tmp, const Eigen::MatrixXd& I) {
  Kt = PHt.transpose();
  llt.solveInPlace(Kt);  // Kt = S⁻¹ H P = Kᵀ (S, P symmetric)
  K = Kt.transpose();
  x.noalias() += K * nu;
  IKH = I;
  IKH.noalias() -= K * H;
  tmp.noalias() = IKH * P;
  P.noalias() = tmp * IKH.transpose();
  KR.noalias() = K * R;
  P.noalias() += KR * K.transpose();
  tmp = P.transpose();
  P += tmp;
  P *= 0.5;
}

}  // namespace mpc::kalman_detail
