#include "sdp/internal/lbfgs.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

namespace ceres_ik {
namespace sdp {
namespace internal {

InnerResult LbfgsSolver::Minimize(Eigen::VectorXd* x, const Eigen::VectorXd& y,
                                  double sigma, double tolerance,
                                  int max_iterations,
                                  Clock::time_point deadline,
                                  InnerObserver* observer) {
  InnerResult res;
  Eigen::VectorXd g(model_.num_vars()), residual;
  double f = model_.Evaluate(*x, y, sigma, &g, &residual);
  model_.Project(*x, &g);
  std::deque<Eigen::VectorXd> S, Yv;
  std::deque<double> rho;
  Eigen::VectorXd d, x_new, g_new(model_.num_vars());
  int stall = 0;
  for (int it = 0; it < max_iterations; ++it) {
    res.gradient_norm = g.norm();
    res.value = f;
    if (!std::isfinite(f) || !std::isfinite(res.gradient_norm)) {
      res.numerical_failure = true;
      return res;
    }
    if (res.gradient_norm <= tolerance) return res;
    if ((it & 63) == 63 && Clock::now() > deadline) return res;
    // Two-loop recursion.
    d = g;
    const int mem = static_cast<int>(S.size());
    std::vector<double> alpha(mem);
    for (int i = mem - 1; i >= 0; --i) {
      alpha[i] = rho[i] * S[i].dot(d);
      d -= alpha[i] * Yv[i];
    }
    if (mem > 0) d *= S.back().dot(Yv.back()) / Yv.back().squaredNorm();
    for (int i = 0; i < mem; ++i) {
      const double beta = rho[i] * Yv[i].dot(d);
      d += (alpha[i] - beta) * S[i];
    }
    d = -d;
    model_.Project(*x, &d);
    double slope = g.dot(d);
    if (!(slope < 0.0)) {
      S.clear();
      Yv.clear();
      rho.clear();
      d = -g;
      slope = -g.squaredNorm();
    }
    double t = 1.0;
    if (S.empty()) t = std::min(1.0, 1.0 / std::max(res.gradient_norm, 1e-300));
    double f_new = 0.0;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      x_new = *x + t * d;
      model_.Retract(&x_new);
      f_new = model_.Evaluate(x_new, y, sigma, nullptr, &residual);
      if (f_new <= f + 1e-4 * t * slope) {
        accepted = true;
        break;
      }
      t *= 0.5;
    }
    ++res.iterations;
    if (!accepted) {
      if (!S.empty()) {
        S.clear();
        Yv.clear();
        rho.clear();
        if (observer != nullptr && !observer->Continue(res.iterations, *x)) {
          res.stopped = true;
          break;
        }
        continue;
      }
      return res;  // no progress possible at this accuracy
    }
    f_new = model_.Evaluate(x_new, y, sigma, &g_new, &residual);
    model_.Project(x_new, &g_new);
    Eigen::VectorXd s = x_new - *x;
    model_.Project(x_new, &s);
    Eigen::VectorXd gt = g;
    model_.Project(x_new, &gt);
    Eigen::VectorXd yv = g_new - gt;
    const double sy = s.dot(yv);
    if (sy > 1e-12 * s.norm() * yv.norm()) {
      S.push_back(std::move(s));
      Yv.push_back(std::move(yv));
      rho.push_back(1.0 / sy);
      if (static_cast<int>(S.size()) > memory_) {
        S.pop_front();
        Yv.pop_front();
        rho.pop_front();
      }
    }
    const double decrease = f - f_new;
    stall = decrease <= 1e-16 * std::max(1.0, std::fabs(f)) ? stall + 1 : 0;
    x->swap(x_new);
    g.swap(g_new);
    f = f_new;
    if (observer != nullptr && !observer->Continue(res.iterations, *x)) {
      res.stopped = true;
      break;
    }
    if (stall >= 10) {
      res.gradient_norm = g.norm();
      res.value = f;
      return res;
    }
  }
  res.gradient_norm = g.norm();
  res.value = f;
  return res;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
