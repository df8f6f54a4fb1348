#include "sdp/internal/trust_region.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ceres_ik {
namespace sdp {
namespace internal {

void TrustRegionSolver::TruncatedCg(const Eigen::VectorXd& g,
                                    Eigen::VectorXd* eta,
                                    Eigen::VectorXd* heta) {
  const int nv = model_.num_vars();
  eta->setZero(nv);
  heta->setZero(nv);
  r_ = g;
  double rr = r_.squaredNorm();
  const double r0 = std::sqrt(rr);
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
    if (std::sqrt(rr_new) <= r0 * std::min(r0, 0.1)) break;
    dlt_ = -r_ + (rr_new / rr) * dlt_;
    rr = rr_new;
  }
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
  Eigen::VectorXd eta(nv), heta(nv), x_new(nv), grad_new(nv), res_new;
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
    hessian_.Linearize(*x, y, sigma, residual, grad_e);
    TruncatedCg(g, &eta, &heta);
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
    } else if (rho > 0.75 && eta.norm() >= 0.99 * radius_) {
      radius_ = std::min(2.0 * radius_, delta_bar);
    }
    if (rho > 0.1 && std::isfinite(f_new) && model_decrease > 0.0) {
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
