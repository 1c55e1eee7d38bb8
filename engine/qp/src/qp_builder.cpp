#include "mpc/qp/qp_builder.hpp"

#include <vector>

#include "mpc/common/error.hpp"

namespace mpc {
namespace {

/// Finite value or ±1e30 (solvers treat |v| ≥ kInfinity as no bound).
double clamp_inf(double v) { return v >= kInfinity ? 1e30 : (v <= -kInfinity ? -1e30 : v); }

/// Upper triangle of a weight block at (offset, offset); diagonal always stored, so a weight
/// set to zero later keeps the pattern.
void add_weight(std::vector<Eigen::Triplet<double>>& t, const Eigen::MatrixXd& W, int offset) {
  for (int j = 0; j < W.cols(); ++j)
    for (int i = 0; i <= j; ++i)
      if (i == j || W(i, j) != 0.0) t.emplace_back(offset + i, offset + j, W(i, j));
}

}  // namespace

QpBuilder::QpBuilder(const MpcProblem& problem) : problem_(problem) {
  problem_.validate();
  const int nx = problem_.nx(), nu = problem_.nu(), N = problem_.horizon;
  layout_ = SparseLayout{nx, nu, N};
  const int n = layout_.n(), m = layout_.m();
  const LinearModel& md = problem_.model;

  // P = blkdiag(Q, ..., Q, QN, R, ..., R): ½xᵀPx + qᵀx equals ½ of the tracking cost up to a constant.
  std::vector<Eigen::Triplet<double>> tp;
  for (int k = 0; k < N; ++k) add_weight(tp, problem_.Q, layout_.state(k));
  add_weight(tp, problem_.QN, layout_.state(N));
  for (int k = 0; k < N; ++k) add_weight(tp, problem_.R, layout_.input(k));
  qp_.P.resize(n, n);
  qp_.P.setFromTriplets(tp.begin(), tp.end());
  qp_.P.makeCompressed();

  // Constraint rows: q_0 = x̂; q_{k+1} − A q_k − B u_k = c; bounds on q_1..q_N and u_0..u_{N-1}.
  std::vector<Eigen::Triplet<double>> ta;
  for (int i = 0; i < nx; ++i) ta.emplace_back(i, layout_.state(0) + i, 1.0);
  for (int k = 0; k < N; ++k) {
    const int row = (k + 1) * nx;
    for (int i = 0; i < nx; ++i) {
      ta.emplace_back(row + i, layout_.state(k + 1) + i, 1.0);
      for (int j = 0; j < nx; ++j)
        if (md.A(i, j) != 0.0) ta.emplace_back(row + i, layout_.state(k) + j, -md.A(i, j));
      for (int j = 0; j < nu; ++j)
        if (md.B(i, j) != 0.0) ta.emplace_back(row + i, layout_.input(k) + j, -md.B(i, j));
    }
  }
  for (int k = 1; k <= N; ++k)
    for (int i = 0; i < nx; ++i) ta.emplace_back(layout_.state_bound_row(k) + i, layout_.state(k) + i, 1.0);
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < nu; ++i) ta.emplace_back(layout_.input_bound_row(k) + i, layout_.input(k) + i, 1.0);
  qp_.A.resize(m, n);
  qp_.A.setFromTriplets(ta.begin(), ta.end());
  qp_.A.makeCompressed();

  qp_.q = Eigen::VectorXd::Zero(n);
  qp_.l = Eigen::VectorXd::Zero(m);
  qp_.u = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < N; ++k) {
    qp_.l.segment((k + 1) * nx, nx) = md.c;
    qp_.u.segment((k + 1) * nx, nx) = md.c;
  }
  set_bounds(problem_.x_min, problem_.x_max, problem_.u_min, problem_.u_max);
  neg_Q_ = -problem_.Q;
  neg_QN_ = -problem_.QN;
  neg_R_ = -problem_.R;
}

void QpBuilder::set_bounds(const Eigen::VectorXd& x_min, const Eigen::VectorXd& x_max, const Eigen::VectorXd& u_min,
                           const Eigen::VectorXd& u_max) {
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  if (x_min.size() != nx || x_max.size() != nx) throw InputError("controller.bounds.state_min", "expected nx entries");
  if (u_min.size() != nu || u_max.size() != nu) throw InputError("controller.bounds.input_min", "expected nu entries");
  for (int k = 1; k <= N; ++k)
    for (int i = 0; i < nx; ++i) {
      qp_.l(layout_.state_bound_row(k) + i) = clamp_inf(x_min(i));
      qp_.u(layout_.state_bound_row(k) + i) = clamp_inf(x_max(i));
    }
  for (int k = 0; k < N; ++k)
    for (int i = 0; i < nu; ++i) {
      qp_.l(layout_.input_bound_row(k) + i) = clamp_inf(u_min(i));
      qp_.u(layout_.input_bound_row(k) + i) = clamp_inf(u_max(i));
    }
  problem_.x_min = x_min;
  problem_.x_max = x_max;
  problem_.u_min = u_min;
  problem_.u_max = u_max;
}

void QpBuilder::update(const Eigen::Ref<const Eigen::VectorXd>& x0, const Eigen::Ref<const Eigen::MatrixXd>& x_ref,
                       const Eigen::Ref<const Eigen::MatrixXd>& u_ref) {
  const int nx = layout_.nx, nu = layout_.nu, N = layout_.N;
  eigen_assert(x0.size() == nx && x_ref.rows() == nx && x_ref.cols() == N + 1);
  eigen_assert(u_ref.rows() == nu && u_ref.cols() == N);
  for (int k = 0; k < N; ++k) qp_.q.segment(layout_.state(k), nx).noalias() = neg_Q_ * x_ref.col(k);
  qp_.q.segment(layout_.state(N), nx).noalias() = neg_QN_ * x_ref.col(N);
  for (int k = 0; k < N; ++k) qp_.q.segment(layout_.input(k), nu).noalias() = neg_R_ * u_ref.col(k);
  qp_.l.head(nx) = x0;
  qp_.u.head(nx) = x0;
}

}  // namespace mpc
