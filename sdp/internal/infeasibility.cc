#include "sdp/internal/infeasibility.h"

#include <cmath>
#include <string>

#include "sdp/internal/certificate.h"

namespace ceres_ik {
namespace sdp {
namespace internal {

InfeasibilityTest::InfeasibilityTest(const Problem& problem, bool boundary)
    : problem_(problem), boundary_(boundary) {}

FarkasCertificate InfeasibilityTest::Test(
    const Model& model, const Eigen::VectorXd& x,
    const std::vector<Eigen::VectorXd>& candidates,
    const MinEigenOptions& eig_options) {
  FarkasCertificate best;
  if (!built_) {
    built_ = true;
    Problem feasibility = problem_;
    feasibility.ClearObjective();
    auto m = std::make_unique<Model>();
    std::string error;
    if (m->Build(feasibility, boundary_, &error) &&
        m->num_blocks() == model.num_blocks() &&
        m->num_alm() == model.num_alm()) {
      constraints_ = std::move(m);
    }
  }
  if (constraints_ == nullptr) return best;
  for (int k = 0; k < model.num_blocks(); ++k)
    constraints_->set_rank(k, model.block(k).rank);
  constraints_->Layout();
  if (constraints_->num_vars() != x.size()) return best;
  for (const Eigen::VectorXd& c : candidates) {
    const double norm = c.norm();
    if (c.size() != constraints_->num_alm() || !(norm > 0.0) ||
        !std::isfinite(norm)) {
      continue;
    }
    const Eigen::VectorXd y = c / norm;
    const Certificate cert =
        ComputeCertificate(*constraints_, x, y, eig_options);
    if (std::isfinite(cert.dual_bound) && cert.dual_bound > best.bound) {
      best.bound = cert.dual_bound;
      best.y = y;
      best.min_eigenvalue = cert.MinEigenvalue();
    }
  }
  return best;
}

}  // namespace internal
}  // namespace sdp
}  // namespace ceres_ik
