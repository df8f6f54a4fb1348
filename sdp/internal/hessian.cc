#include "sdp/internal/hessian.h"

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
  model_.Coefficients(lambda, &coef_);
  model_.Weingarten(x, grad_e, &wein_);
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
