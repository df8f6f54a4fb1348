#include "sdp/internal/trust_region.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ceres_ik {
namespace sdp {
namespace internal {
namespace {
// Smallest radius an inner solve starts from, relative to sqrt(sum_k n_k).
constexpr double kMinStartRadius = 1e-8;
// Most CG steps TruncatedPcg records for ReplayPcg (theta1's solves after
// a rejection: 1-6).
constexpr int kMaxReplaySteps = 64;
}  // namespace

TrustRegionSolver::TrustRegionSolver(const Model& model,
                                     const TrustRegionOptions& options)
    : model_(model),
      options_(options),
      hessian_(model),
      preconditioner_(model) {}

double TrustRegionSolver::TruncatedPcg(const Eigen::VectorXd& x,
                                       const Eigen::VectorXd& g,
                                       Eigen::VectorXd* eta,
                                       Eigen::VectorXd* heta) {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  r_ = g;
  const double r0 = r_.norm();
  const double target =
      std::max(options_.cg_relative_tolerance, std::min(r0, 0.1));
  // A preconditioner formed at an earlier iterate is projected onto the
  // current tangent space (P M^{-1} P stays positive definite there).
  const bool stale = prec_age_ > 0 || preconditioner_.project_output();
  preconditioner_.Apply(r_, &z_);
  ++preconditioner_applies_;
  if (stale) model_.Project(x, &z_);
  double z_r = z_.dot(r_);
  double d_pd = z_r, e_pd = 0.0, e_pe = 0.0;
  // The first kMaxReplaySteps directions and their Hessian products are
  // computed in place in the replay record (no copies), later ones in
  // dlt_ / hd_; the same arithmetic either way.
  // Reserved, so that growing the record never moves the slot `dlt` and
  // `hd` refer to.
  cg_d_.reserve(kMaxReplaySteps);
  cg_hd_.reserve(kMaxReplaySteps);
  const auto direction = [&](int cg) -> Eigen::VectorXd& {
    if (cg >= kMaxReplaySteps) return dlt_;
    while (static_cast<int>(cg_d_.size()) <= cg) {
      cg_d_.emplace_back();
      cg_hd_.emplace_back();
    }
    return cg_d_[cg];
  };
  direction(0) = -z_;
  const int max_cg = std::min(nv, 500);
  const double rad2 = radius_ * radius_;
  cg_steps_.clear();
  replay_valid_ = true;
  replay_radius_ = radius_;
  for (int cg = 0; cg < max_cg; ++cg) {
    Eigen::VectorXd& dlt = direction(cg);
    Eigen::VectorXd& hd = cg < kMaxReplaySteps ? cg_hd_[cg] : hd_;
    hessian_.Apply(dlt, &hd);
    ++cg_iterations_;
    const double kappa = dlt.dot(hd);
    const double alpha = z_r / kappa;
    const double e_pe_new = e_pe + 2.0 * alpha * e_pd + alpha * alpha * d_pd;
    if (cg < kMaxReplaySteps) {
      cg_steps_.push_back({kappa, alpha, e_pe, e_pd, d_pd});
    } else {
      replay_valid_ = false;
    }
    if (kappa <= 0.0 || e_pe_new >= rad2) {
      const double tau =
          (-e_pd + std::sqrt(e_pd * e_pd + d_pd * (rad2 - e_pe))) / d_pd;
      *eta += tau * dlt;
      *heta += tau * hd;
      return e_pe + 2.0 * tau * e_pd + tau * tau * d_pd;
    }
    e_pe = e_pe_new;
    *eta += alpha * dlt;
    *heta += alpha * hd;
    r_ += alpha * hd;
    if (r_.norm() <= r0 * target) break;
    preconditioner_.Apply(r_, &z_);
    ++preconditioner_applies_;
    if (stale) model_.Project(x, &z_);
    const double z_r_old = z_r;
    z_r = z_.dot(r_);
    const double beta = z_r / z_r_old;
    // In place past the record (as before), else into the next slot.
    direction(cg + 1) = -z_ + beta * dlt;
    e_pd = beta * (e_pd + alpha * d_pd);
    d_pd = z_r + beta * beta * d_pd;
  }
  return e_pe;
}

double TrustRegionSolver::ReplayPcg(Eigen::VectorXd* eta,
                                    Eigen::VectorXd* heta) {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  const double rad2 = radius_ * radius_;
  double e_pe = 0.0;
  for (size_t j = 0; j < cg_steps_.size(); ++j) {
    const CgStep& s = cg_steps_[j];
    const double e_pe_new =
        s.e_pe + 2.0 * s.alpha * s.e_pd + s.alpha * s.alpha * s.d_pd;
    replayed_work_ += 2;
    if (s.kappa <= 0.0 || e_pe_new >= rad2) {
      const double tau =
          (-s.e_pd + std::sqrt(s.e_pd * s.e_pd + s.d_pd * (rad2 - s.e_pe))) /
          s.d_pd;
      *eta += tau * cg_d_[j];
      *heta += tau * cg_hd_[j];
      return s.e_pe + 2.0 * tau * s.e_pd + tau * tau * s.d_pd;
    }
    e_pe = e_pe_new;
    *eta += s.alpha * cg_d_[j];
    *heta += s.alpha * cg_hd_[j];
  }
  // The recorded solve ended inside (residual target): so does this one.
  return e_pe;
}

void TrustRegionSolver::TruncatedCg(const Eigen::VectorXd& g,
                                    Eigen::VectorXd* eta,
                                    Eigen::VectorXd* heta) {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  r_ = g;
  double rr = r_.squaredNorm();
  const double r0 = std::sqrt(rr);
  const double target =
      std::max(options_.cg_relative_tolerance, std::min(r0, 0.1));
  dlt_ = -r_;
  const int max_cg = std::min(nv, 500);
  for (int cg = 0; cg < max_cg; ++cg) {
    hessian_.Apply(dlt_, &hd_);
    ++cg_iterations_;
    const double kappa = dlt_.dot(hd_);
    const double alpha = rr / kappa;
    const double ee = eta->squaredNorm();
    eta_try_ = *eta + alpha * dlt_;
    if (kappa <= 0.0 || eta_try_.squaredNorm() >= radius_ * radius_) {
      const double dd = dlt_.squaredNorm(), ed = eta->dot(dlt_);
      const double tau =
          (-ed + std::sqrt(ed * ed + dd * (radius_ * radius_ - ee))) / dd;
      *eta += tau * dlt_;
      *heta += tau * hd_;
      break;
    }
    eta->swap(eta_try_);
    *heta += alpha * hd_;
    // Apply() returns tangent vectors, so r and dlt stay tangent without
    // the two projections per step the previous version made.
    r_ += alpha * hd_;
    const double rr_new = r_.squaredNorm();
    if (std::sqrt(rr_new) <= r0 * target) break;
    dlt_ = -r_ + (rr_new / rr) * dlt_;
    rr = rr_new;
  }
}

double TrustRegionSolver::ProductFlops() const {
  // 4 per visited position and factor column (both triangles, 2 S U and the
  // penalty term), the low-rank objective's 4 n q per column, and ~10 per
  // variable for the rest.
  double hv = 10.0 * model_.num_vars();
  for (const Block& b : model_.blocks()) {
    const double visited =
        b.low_rank_c()
            ? static_cast<double>(b.alm_pos.size()) + b.n * b.cs.size()
            : static_cast<double>(b.prow.size());
    hv += 4.0 * (visited + b.cidx.size()) * b.rank;
  }
  return hv;
}

bool TrustRegionSolver::Amortized() const {
  return static_cast<double>(cg_iterations_ + preconditioner_applies_ +
                             replayed_work_ - work_at_setup_) *
             ProductFlops() >=
         preconditioner_.setup_flops();
}

bool TrustRegionSolver::RenewalDue() const {
  if (pcg_runs_ == 0) return false;
  // The set-up at its double-precision flops also for a single-precision
  // factor (half the flops): at half, theta2 seeds 1-5 took 1-8% more
  // instructions.
  const double setup = preconditioner_.setup_flops() / ProductFlops();
  const double since = static_cast<double>(
      cg_iterations_ + preconditioner_applies_ - real_work_at_setup_);
  return static_cast<double>(last_pcg_work_) * pcg_runs_ >= setup + since;
}

InnerResult TrustRegionSolver::Minimize(Eigen::VectorXd* x,
                                        const Eigen::VectorXd& y, double sigma,
                                        double tolerance, int max_iterations,
                                        Clock::time_point deadline,
                                        InnerObserver* observer) {
  InnerResult res;
  const int nv = model_.num_vars();
  Eigen::VectorXd g(nv), residual, grad_e(nv);
  double f = model_.Evaluate(*x, y, sigma, &grad_e, &residual);
  double delta_bar = 0.0;
  for (const Block& b : model_.blocks()) delta_bar += b.n;
  delta_bar = std::sqrt(delta_bar);
  if (radius_ <= 0.0) radius_ = delta_bar / 8.0;
  // A radius that collapsed in the previous solve (round-off at a large
  // penalty) starts the next subproblem (new y, sigma) from a floor:
  // otherwise every later solve gave up after 2-3 rejected steps with a
  // growing gradient, and the multiplier updates y -= sigma h at sigma 1e10
  // ran away (hinf2: objective 10.97 -> 8e-5 within one level).
  radius_ = std::max(radius_, kMinStartRadius * delta_bar);
  // Formed anew in every solve, unless its set-up has not paid for itself
  // yet (Amortized) or it is dense (RenewalDue decides) at the same ranks;
  // it is then applied as a stale one (projected).
  if (prec_valid_ && x_prec_size_ == nv &&
      (preconditioner_.dense() || !Amortized())) {
    prec_age_ = std::max(prec_age_, 1);
  } else {
    prec_valid_ = false;
  }
  Eigen::VectorXd eta(nv), heta(nv), x_new(nv), grad_new(nv), res_new;
  replay_valid_ = false;  // new y or sigma: another Hessian
  for (int it = 0; it < max_iterations; ++it) {
    g = grad_e;
    model_.Project(*x, &g);
    res.gradient_norm = g.norm();
    res.value = f;
    if (!std::isfinite(f) || !std::isfinite(res.gradient_norm)) {
      res.numerical_failure = true;
      return res;
    }
    if (res.gradient_norm <= tolerance) return res;
    if (Clock::now() > deadline) return res;
    if (options_.stall_window > 0) {
      // Stall: the best gradient norm did not halve over the last window
      // and L fell by less than stall_fraction of its decrease in this
      // solve (a long curved valley of the exact-fit IK relaxations:
      // thousands of radius-limited steps of ~1e-13 each). Only while the
      // preconditioner is in use: without it the test changed control1's
      // path to 13 staircase levels and no convergence.
      if (it == 0) f_start_ = f;
      window_best_ = it == 0 ? res.gradient_norm
                             : std::min(window_best_, res.gradient_norm);
      if (it % options_.stall_window == 0) {
        if (it > 0 && prec_valid_ && !(window_best_ < 0.5 * window_start_) &&
            !(window_f_ - f > options_.stall_fraction * (f_start_ - f))) {
          res.stalled = true;
          return res;
        }
        window_start_ = window_best_;
        window_f_ = f;
      }
    }
    hessian_.Linearize(*x, y, sigma, residual, grad_e);
    double eta_norm2 = -1.0;  // ||eta||_M^2 when preconditioned
    if (options_.preconditioner && model_.num_alm() > 0 &&
        (prec_wanted_ || options_.preconditioner_min_cg_iterations == 0)) {
      // A dense factorisation is kept across steps, solves and sigma
      // changes until RenewalDue: a preconditioner formed at an earlier
      // iterate or sigma is still positive definite (projected), only the
      // CG steps grow (theta2, Sec. 7.10: 2-10% fewer instructions than
      // Amortized after preconditioner_refresh steps and on a new sigma).
      // A sparse one (cheap) is formed on every new sigma as before: with
      // the Amortized rule for all, the IK hand_all_noisy_2 took 1059
      // instead of 978 TR steps.
      bool refresh = !prec_valid_;
      if (prec_valid_ && preconditioner_.dense()) {
        refresh = RenewalDue();
      } else if (prec_valid_) {
        refresh = sigma != prec_sigma_ ||
                  (prec_age_ >= options_.preconditioner_refresh && Amortized());
      }
      if (refresh) {
        prec_age_ = 0;
        prec_sigma_ = sigma;
        ++preconditioner_setups_;
        prec_valid_ = preconditioner_.Setup(
            *x, sigma,
            options_.preconditioner_curvature * hessian_.CurvatureScale());
        x_prec_size_ = nv;
        work_at_setup_ =
            cg_iterations_ + preconditioner_applies_ + replayed_work_;
        real_work_at_setup_ = cg_iterations_ + preconditioner_applies_;
        pcg_runs_ = 0;
        replay_valid_ = false;
      }
    }
    if (prec_valid_ && options_.replay_rejected && replay_valid_ &&
        radius_ < replay_radius_) {
      eta_norm2 = ReplayPcg(&eta, &heta);
    } else if (prec_valid_) {
      const long work_before = cg_iterations_ + preconditioner_applies_;
      eta_norm2 = TruncatedPcg(*x, g, &eta, &heta);
      last_pcg_work_ = cg_iterations_ + preconditioner_applies_ - work_before;
      ++pcg_runs_;
    } else {
      const long cg_before = cg_iterations_;
      TruncatedCg(g, &eta, &heta);
      if (cg_iterations_ - cg_before >=
          options_.preconditioner_min_cg_iterations) {
        prec_wanted_ = true;
      }
    }
    const double model_decrease = -(g.dot(eta) + 0.5 * eta.dot(heta));
    x_new = *x + eta;
    model_.Retract(&x_new);
    const double f_new = model_.Evaluate(x_new, y, sigma, &grad_new, &res_new);
    const double reg = 1e3 * std::numeric_limits<double>::epsilon() *
                       std::max(1.0, std::fabs(f));
    const double rho = (f - f_new + reg) / (model_decrease + reg);
    ++res.iterations;
    if (!(rho >= 0.25) || !std::isfinite(f_new)) {
      radius_ *= 0.25;
    } else if (rho > 0.75 &&
               (eta_norm2 >= 0.0 ? std::sqrt(eta_norm2) : eta.norm()) >=
                   0.99 * radius_) {
      radius_ = std::min(2.0 * radius_, delta_bar);
    }
    if (rho > 0.1 && std::isfinite(f_new) && model_decrease > 0.0) {
      replay_valid_ = false;
      ++prec_age_;
      x->swap(x_new);
      grad_e.swap(grad_new);
      residual.swap(res_new);
      f = f_new;
    } else if (radius_ < 1e-14 * delta_bar) {
      res.gradient_norm = g.norm();
      return res;  // cannot make progress at this accuracy
    }
    if (observer != nullptr && !observer->Continue(res.iterations, *x)) {
      res.stopped = true;
      break;
    }
  }
  g = grad_e;
  model_.Project(*x, &g);
  res.gradient_norm = g.norm();
  res.value = f;
  return res;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
