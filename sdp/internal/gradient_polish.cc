#include "sdp/internal/gradient_polish.h"

#include <algorithm>
#include <cmath>

#include "sdp/internal/hessian.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

double PolishByGradient(const Model& model, Eigen::VectorXd* x,
                        const Eigen::VectorXd& y, double sigma,
                        double tolerance, int max_steps,
                        Clock::time_point deadline) {
  const int nv = model.num_vars();
  Eigen::VectorXd ge(nv), g(nv), residual, eta(nv), r(nv), p(nv), hp(nv),
      xt(nv), ge_t(nv), g_t(nv), res_t;
  double f = model.Evaluate(*x, y, sigma, &ge, &residual);
  g = ge;
  model.Project(*x, &g);
  double gn = g.norm();
  AugmentedLagrangianHessian hessian(model);
  for (int step = 0; step < max_steps && gn > tolerance; ++step) {
    if (Clock::now() > deadline) break;
    hessian.Linearize(*x, y, sigma, residual, ge);
    eta.setZero();
    r = g;
    p = -r;
    double rr = r.squaredNorm();
    const int max_cg = std::min(nv, 1000);
    for (int cg = 0; cg < max_cg; ++cg) {
      hessian.Apply(p, &hp);
      const double kappa = p.dot(hp);
      if (!(kappa > 0.0)) {
        if (cg == 0) eta = -g;
        break;
      }
      const double a = rr / kappa;
      eta += a * p;
      r += a * hp;
      const double rr_new = r.squaredNorm();
      if (std::sqrt(rr_new) <= 1e-2 * gn) break;
      p = -r + (rr_new / rr) * p;
      rr = rr_new;
    }
    bool accepted = false;
    for (double t = 1.0; t > 1e-3; t *= 0.5) {
      xt = *x + t * eta;
      model.Retract(&xt);
      const double f_t = model.Evaluate(xt, y, sigma, &ge_t, &res_t);
      g_t = ge_t;
      model.Project(xt, &g_t);
      const double gn_t = g_t.norm();
      // f must not rise beyond its noise: a smaller gradient alone could
      // lead to another (non-minimal) stationary point.
      if (std::isfinite(gn_t) && gn_t < (1.0 - 0.1 * t) * gn &&
          f_t <= f + 1e-10 * (1.0 + std::fabs(f))) {
        f = f_t;
        x->swap(xt);
        ge.swap(ge_t);
        g.swap(g_t);
        residual.swap(res_t);
        gn = gn_t;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
  }
  return gn;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
