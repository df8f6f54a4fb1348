#include "sdp/internal/hessian.h"

#include <cmath>

namespace ceres_ik {
namespace sdp {
namespace internal {

void AugmentedLagrangianHessian::Linearize(const Eigen::VectorXd& x,
                                           const Eigen::VectorXd& y,
                                           double sigma,
                                           const Eigen::VectorXd& residual,
                                           const Eigen::VectorXd& grad_e) {
  x_ = &x;
  sigma_ = sigma;
  const Eigen::VectorXd lambda = y - sigma * residual;
  model_.Coefficients(lambda, &coef_, true);
  model_.Weingarten(x, grad_e, &wein_);
}

double AugmentedLagrangianHessian::CurvatureScale() const {
  double s2 = 0.0;
  int n = 0;
  for (int k = 0; k < model_.num_blocks(); ++k) {
    const Block& b = model_.block(k);
    n += b.n;
    for (size_t p = 0; p < b.prow.size(); ++p) {
      const double c = 2.0 * (coef_[k][p] + (b.low_rank_c() ? b.pc[p] : 0.0));
      s2 += (b.prow[p] == b.pcol[p] ? 1.0 : 2.0) * c * c;
    }
  }
  return n > 0 ? std::sqrt(s2 / n) : 0.0;
}

void AugmentedLagrangianHessian::Apply(const Eigen::VectorXd& u,
                                       Eigen::VectorXd* out) {
  out->setZero(model_.num_vars());
  model_.ApplyCoefficients(coef_, u, out);
  if (model_.num_alm() > 0 && sigma_ > 0.0) {
    model_.LinearizedA(*x_, u, &lin_);
    w_ = sigma_ * lin_;
    model_.ApplyConstraints(*x_, w_, out);
  }
  model_.ApplyWeingarten(wein_, u, out);
  model_.Project(*x_, out);
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
