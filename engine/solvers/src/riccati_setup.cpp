// Riccati setup: the stage blocks Q_k, R_k, A_k, B_k read from the sparse QP (its SparseLayout
// structure checked), the convexity of the weights, the initial state, offsets and boxes from
// l and u; the updates; the settings and the choice of stage shape.
#include <algorithm>
#include <cmath>

#include "mpc/common/error.hpp"
#include "riccati_solver.hpp"

namespace mpc::detail::riccati {

template <int NX, int NU, int MaxX, int MaxU>
RiccatiSolver<NX, NU, MaxX, MaxU>::RiccatiSolver(const SparseLayout& layout, const RiccatiSettings& settings)
    : SolverBase(RiccatiInfo{}, settings.max_iter + 1, layout.n(), layout.m()),
      settings_(settings),
      layout_(layout),
      nx_(layout.nx),
      nu_(layout.nu),
      N_(layout.N),
      ne_((layout.N + 1) * layout.nx) {
  stage_.resize(static_cast<std::size_t>(N_) + 1);
  for (Stage& s : stage_) {
    s.A = MatXX::Zero(nx_, nx_);
    s.B = MatXU::Zero(nx_, nu_);
    s.Q = MatXX::Zero(nx_, nx_);
    s.R = MatUU::Zero(nu_, nu_);
    s.P = MatXX::Zero(nx_, nx_);
    s.K = MatUX::Zero(nu_, nx_);
    s.BAt = MatWX::Zero(nu_ + nx_, nx_);
    s.W = MatWW::Zero(nu_ + nx_, nu_ + nx_);
    s.W_inv = VecW::Zero(nu_ + nx_);
    // Computing once on an identity sizes each factor's storage; later compute() reuses it.
    s.H.compute(MatUU::Identity(nu_, nu_));
    s.q_check.compute(MatXX::Identity(nx_, nx_));
    s.r_check.compute(MatUU::Identity(nu_, nu_));
  }
  PB_ = MatXU::Zero(nx_, nu_);
  PA_ = MatXX::Zero(nx_, nx_);
  Acl_ = MatXX::Zero(nx_, nx_);
  Rt_ = MatUU::Zero(nu_, nu_);
  Huu_ = MatUU::Zero(nu_, nu_);
  Hux_ = MatUX::Zero(nu_, nx_);
  Psym_ = MatXX::Zero(nx_, nx_);
  w_ = VecX::Zero(nx_);
  hu_ = VecU::Zero(nu_);
  vu_ = VecU::Zero(nu_);
  M_ = MatWX::Zero(nu_ + nx_, nx_);
  lw_ = VecW::Zero(nu_ + nx_);
  w2_ = VecX::Zero(nx_);
  for (Eigen::VectorXd* v :
       {&h_,        &h_diag_,   &lb_,         &ub_,         &has_l_,  &has_u_,  &z_,      &t_l_,
        &t_u_,      &lam_l_,    &lam_u_,      &hz_,         &aty_,    &r_d_,    &r_pl_,   &r_pu_,
        &grad_,     &dz_,       &dt_l_,       &dt_u_,       &dlam_l_, &dlam_u_, &rc_l_,   &rc_u_,
        &dt_l_aff_, &dt_u_aff_, &dlam_l_aff_, &dlam_u_aff_, &inv_tl_, &inv_tu_, &inv_ll_, &inv_lu_}) {
    *v = Eigen::VectorXd::Zero(n_);
  }
  for (Eigen::VectorXd* v : {&b_, &pi_, &r_e_, &p_, &dpi_, &pr_}) *v = Eigen::VectorXd::Zero(ne_);
  guess_.assign(static_cast<std::size_t>(n_), 0);
  last_guess_.assign(static_cast<std::size_t>(n_), 0);
  tried_guess_.assign(static_cast<std::size_t>(n_), 0);
  for (Eigen::VectorXd* v :
       {&pen_, &y_box_, &keep_z_, &keep_tl_, &keep_tu_, &keep_ll_, &keep_lu_, &atp_, &keep_hz_, &keep_atp_}) {
    *v = Eigen::VectorXd::Zero(n_);
  }
  keep_pi_ = Eigen::VectorXd::Zero(ne_);
  keep_re_ = Eigen::VectorXd::Zero(ne_);
  result_.x = Eigen::VectorXd::Zero(n_);
  result_.y = Eigen::VectorXd::Zero(m_);
  result_.primal_infeasibility_certificate = Eigen::VectorXd::Zero(m_);
  result_.dual_infeasibility_certificate = Eigen::VectorXd::Zero(n_);
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::extract_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (P_upper.rows() != n_ || P_upper.cols() != n_ || A.rows() != m_ || A.cols() != n_) return false;
  if (!P_upper.isCompressed() || !A.isCompressed()) return false;
  for (Stage& s : stage_) {
    s.A.setZero();
    s.B.setZero();
    s.Q.setZero();
    s.R.setZero();
  }
  if (!extract_weights(P_upper) || !extract_dynamics(A)) return false;
  classify_weights();
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
int RiccatiSolver<NX, NU, MaxX, MaxU>::block_of(int j, int& offset) const {
  const int n_states = (N_ + 1) * nx_;
  if (j < n_states) {
    offset = j % nx_;
    return j / nx_;
  }
  offset = (j - n_states) % nu_;
  return N_ + 1 + (j - n_states) / nu_;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::extract_weights(const SparseMatrix& P_upper) {
  // P = blkdiag(Q_0, ..., Q_N, R_0, ..., R_{N-1}), upper triangle.
  const int N = N_;
  const int* outer = P_upper.outerIndexPtr();
  const int* inner = P_upper.innerIndexPtr();
  const double* val = P_upper.valuePtr();
  for (int j = 0; j < n_; ++j) {
    int oj = 0;
    const int bj = block_of(j, oj);
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      const int i = inner[p];
      if (i > j) return false;
      int oi = 0;
      const int bi = block_of(i, oi);
      if (bi != bj) {
        if (val[p] != 0.0) return false;  // coupling between stages: not this structure
        continue;
      }
      if (bj <= N) {
        stage_[bj].Q(oi, oj) = val[p];
        stage_[bj].Q(oj, oi) = val[p];
      } else {
        stage_[bj - N - 1].R(oi, oj) = val[p];
        stage_[bj - N - 1].R(oj, oi) = val[p];
      }
    }
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::extract_dynamics(const SparseMatrix& A) {
  // A: rows 0..nx-1 select q_0; rows (k+1) nx + i are q_{k+1,i} − A_k(i,:) q_k − B_k(i,:) u_k;
  // bound row (N+1) nx + r selects z_{nx + r}.
  const int nx = nx_, N = N_;
  const int n_states = (N + 1) * nx;
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* val = A.valuePtr();
  int units = 0;
  for (int j = 0; j < n_; ++j) {
    int oj = 0;
    const int bj = block_of(j, oj);
    for (int p = outer[j]; p < outer[j + 1]; ++p) {
      const int r = inner[p];
      const double v = val[p];
      if (r < n_states) {
        const int row_block = r / nx;  // 0: initial state, k + 1: dynamics of stage k
        const int i = r % nx;
        if (bj == row_block && oj == i) {  // coefficient of q_{k+1,i} (or q_{0,i})
          if (std::abs(v - 1.0) > kUnitTolerance) return false;
          ++units;
        } else if (row_block >= 1 && bj == row_block - 1) {
          stage_[bj].A(i, oj) = -v;
        } else if (row_block >= 1 && bj == N + 1 + row_block - 1) {
          stage_[row_block - 1].B(i, oj) = -v;
        } else if (v != 0.0) {
          return false;
        }
      } else {
        if (j == nx + (r - n_states)) {
          if (std::abs(v - 1.0) > kUnitTolerance) return false;
          ++units;
        } else if (v != 0.0) {
          return false;
        }
      }
    }
  }
  return units == n_states + (n_ - nx);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::classify_weights() {
  const int nx = nx_, nu = nu_, N = N_;
  for (Stage& s : stage_) {
    s.BAt.topRows(nu) = s.B.transpose();
    s.BAt.bottomRows(nx) = s.A.transpose();
  }
  // Diagonal weights (the usual MPC tuning; QN from the Riccati equation is dense): their
  // products are elementwise and the stage matrices start from their diagonals, which keeps
  // the dense Q_k, R_k out of the cache.
  for (int k = 0; k <= N; ++k) {
    Stage& s = stage_[k];
    s.diagonal = true;
    for (int c = 0; c < nx; ++c) {
      for (int i = 0; i < nx; ++i) s.diagonal = s.diagonal && (i == c || s.Q(i, c) == 0.0);
    }
    for (int c = 0; k < N && c < nu; ++c) {
      for (int i = 0; i < nu; ++i) s.diagonal = s.diagonal && (i == c || s.R(i, c) == 0.0);
    }
    xs(h_diag_, k) = s.Q.diagonal();
    if (k < N) us(h_diag_, k) = s.R.diagonal();
  }
  double hmax = 1.0;
  for (int k = 0; k <= N; ++k) {
    hmax = std::max(hmax, stage_[k].Q.diagonal().cwiseAbs().maxCoeff());
    if (k < N) hmax = std::max(hmax, stage_[k].R.diagonal().cwiseAbs().maxCoeff());
  }
  polish_rho_ = kPolishPenalty * hmax;
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::check_convexity() {
  for (int k = 0; k <= N_; ++k) {
    Stage& s = stage_[k];
    const double sx = kConvexityTolerance * std::max(1.0, s.Q.diagonal().cwiseAbs().maxCoeff());
    PA_ = s.Q;
    PA_.diagonal().array() += sx;
    s.q_check.compute(PA_);
    if (s.q_check.info() != Eigen::Success) return false;
    if (k == N_) break;
    const double su = kConvexityTolerance * std::max(1.0, s.R.diagonal().cwiseAbs().maxCoeff());
    Huu_ = s.R;
    Huu_.diagonal().array() += su;
    s.r_check.compute(Huu_);
    if (s.r_check.info() != Eigen::Success) return false;
  }
  return true;
}

template <int NX, int NU, int MaxX, int MaxU>
SolveStatus RiccatiSolver<NX, NU, MaxX, MaxU>::setup(const Qp& qp) {
  if (!begin_setup(qp, n_, m_)) return setup_status_;
  if (qp.n() != n_ || qp.m() != m_ || !extract_matrices(qp.P, qp.A)) return end_setup(SolveStatus::invalid_input);
  convex_ = check_convexity();
  h_ = qp.q;
  load_bounds(qp.l, qp.u);
  return end_setup(convex_ ? SolveStatus::unsolved : SolveStatus::non_convex);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::update_q(const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (!accepts_data()) return;
  check_q_size(q);
  h_ = q;
  q_valid_ = all_qp_finite(h_);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::update_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                                                      const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (!accepts_data()) return;
  check_bounds_size(l, u);
  load_bounds(l, u);
}

template <int NX, int NU, int MaxX, int MaxU>
void RiccatiSolver<NX, NU, MaxX, MaxU>::load_bounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                                                    const Eigen::Ref<const Eigen::VectorXd>& u) {
  bounds_valid_ = all_bounds_ok(l, u);
  // Equality rows: x̂ and c_k, l = u required (finite).
  for (int i = 0; i < ne_; ++i) {
    const double li = l[i], ui = u[i];
    if (!qp_finite(li) || !qp_finite(ui) || std::abs(ui - li) > kEqualityRowTolerance * std::max(1.0, std::abs(li))) {
      bounds_valid_ = false;
      b_[i] = 0.0;
      continue;
    }
    b_[i] = li;
  }
  // Box rows: bound row ne + r constrains z_{nx + r}.
  n_constraints_ = 0;
  for (int j = 0; j < nx_; ++j) {
    lb_[j] = ub_[j] = has_l_[j] = has_u_[j] = 0.0;
  }
  for (int j = nx_; j < n_; ++j) {
    const int row = ne_ + (j - nx_);
    const double li = l[row], ui = u[row];
    const bool fl = qp_finite(li);  // a finite side (infinite ones are no bound)
    const bool fu = qp_finite(ui);
    has_l_[j] = fl ? 1.0 : 0.0;
    has_u_[j] = fu ? 1.0 : 0.0;
    lb_[j] = fl ? li : 0.0;
    ub_[j] = fu ? ui : 0.0;
    n_constraints_ += (fl ? 1 : 0) + (fu ? 1 : 0);
  }
}

template <int NX, int NU, int MaxX, int MaxU>
bool RiccatiSolver<NX, NU, MaxX, MaxU>::update_matrices(const SparseMatrix& P_upper, const SparseMatrix& A) {
  if (!accepts_data()) return false;
  if (P_upper.rows() != n_ || P_upper.cols() != n_ || A.rows() != m_ || A.cols() != n_) return false;
  if (!check_matrix_values(P_upper, A)) return true;  // refused by the next solve
  if (!extract_matrices(P_upper, A)) {
    setup_status_ = SolveStatus::invalid_input;  // stage data now inconsistent: a new setup is needed
    return false;
  }
  convex_ = check_convexity();
  setup_status_ = convex_ ? SolveStatus::unsolved : SolveStatus::non_convex;
  return true;
}

MPC_RICCATI_INSTANTIATE

}  // namespace mpc::detail::riccati

namespace mpc {

std::vector<std::string> RiccatiSettings::validate() const {
  detail::SettingsCheck c("riccati");
  c.positive("eps_abs", eps_abs);
  c.non_negative("eps_rel", eps_rel);
  c.positive("eps_gap", eps_gap);
  c.at_least("max_iter", max_iter, 1);
  c.require(time_limit >= 0.0 && std::isfinite(time_limit), "time_limit", "must be >= 0 (0 = none)", time_limit);
  c.require(step_fraction > 0.0 && step_fraction < 1.0, "step_fraction", "must be in (0, 1)", step_fraction);
  c.positive("mu0", mu0);
  c.positive("warm_push", warm_push);
  c.positive("eps_prim_inf", eps_prim_inf);
  return std::move(c).messages();
}

std::unique_ptr<QpSolver> make_riccati_solver(const MpcProblem& problem, const RiccatiSettings& settings) {
  detail::throw_if_invalid(settings.validate());
  const SparseLayout layout{problem.nx(), problem.nu(), problem.horizon};
  if (layout.nx < 1) throw InputError("model.A", "need at least one state");
  if (layout.nu < 1) throw InputError("model.B", "need at least one input");
  if (layout.N < 1) throw InputError("controller.horizon", "must be >= 1, got " + std::to_string(layout.N));
  // Compile-time stage sizes of the shipped robots (Tumbller 4/1, quadrotor 8/3) let Eigen unroll
  // the stage kernels; other sizes up to kMaxStageSize use stack-sized blocks, larger ones heap
  // blocks sized here.
  constexpr int D = Eigen::Dynamic;
  if (layout.nx == 4 && layout.nu == 1)
    return std::make_unique<detail::riccati::RiccatiSolver<4, 1, 4, 1>>(layout, settings);
  if (layout.nx == 8 && layout.nu == 3)
    return std::make_unique<detail::riccati::RiccatiSolver<8, 3, 8, 3>>(layout, settings);
  if (layout.nx <= detail::riccati::kMaxStageSize && layout.nu <= detail::riccati::kMaxStageSize) {
    return std::make_unique<
        detail::riccati::RiccatiSolver<D, D, detail::riccati::kMaxStageSize, detail::riccati::kMaxStageSize>>(layout,
                                                                                                              settings);
  }
  return std::make_unique<detail::riccati::RiccatiSolver<D, D, D, D>>(layout, settings);
}

}  // namespace mpc
