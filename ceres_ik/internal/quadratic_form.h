// Linear and quadratic forms in a vector of variables x with x_0 = 1: the
// polynomial algebra of the moment relaxation (moment_relaxation.h), where a
// degree-2 polynomial in x is a linear function of X = x x^T.
#ifndef CERES_IK_INTERNAL_QUADRATIC_FORM_H_
#define CERES_IK_INTERNAL_QUADRATIC_FORM_H_

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace ceres_ik {
namespace internal {

// sum_k coefficient_k x_{variable_k}; variable 0 is the constant 1. Terms
// may repeat a variable (they add up).
struct Term {
  int variable = 0;
  double coefficient = 0.0;
};
using LinearForm = std::vector<Term>;

// *out += scale * form.
inline void AddScaled(const LinearForm& form, double scale, LinearForm* out) {
  if (scale == 0.0) return;
  for (const Term& t : form)
    out->push_back({t.variable, scale * t.coefficient});
}

// The same form with each variable once (in increasing order) and no zero
// coefficients.
inline LinearForm Merged(LinearForm form) {
  std::sort(form.begin(), form.end(), [](const Term& a, const Term& b) {
    return a.variable < b.variable;
  });
  LinearForm out;
  for (const Term& t : form) {
    if (!out.empty() && out.back().variable == t.variable) {
      out.back().coefficient += t.coefficient;
    } else {
      out.push_back(t);
    }
  }
  out.erase(std::remove_if(out.begin(), out.end(),
                           [](const Term& t) { return t.coefficient == 0.0; }),
            out.end());
  return out;
}

// coefficient * x_a * x_b with a <= b.
struct Monomial {
  int a = 0;
  int b = 0;
  double coefficient = 0.0;
};

// A polynomial of degree <= 2 in x, sum over monomials.
class QuadraticForm {
 public:
  // += scale * u(x) * v(x).
  void AddProduct(const LinearForm& u, const LinearForm& v,
                  double scale = 1.0) {
    for (const Term& s : u) {
      for (const Term& t : v) {
        const double c = scale * s.coefficient * t.coefficient;
        if (c != 0.0) {
          terms_.push_back({std::min(s.variable, t.variable),
                            std::max(s.variable, t.variable), c});
        }
      }
    }
  }
  // += scale * u(x) (times x_0 = 1).
  void AddLinear(const LinearForm& u, double scale = 1.0) {
    for (const Term& t : u) {
      if (t.coefficient != 0.0) {
        terms_.push_back({0, t.variable, scale * t.coefficient});
      }
    }
  }
  void AddConstant(double c) {
    if (c != 0.0) terms_.push_back({0, 0, c});
  }
  // Merges equal monomials (in increasing (a, b) order) and drops those with
  // |coefficient| <= absolute_tolerance: the products of unit axes leave
  // round-off (~1e-17) where the exact coefficient is 0.
  void Compress(double absolute_tolerance) {
    std::sort(terms_.begin(), terms_.end(),
              [](const Monomial& p, const Monomial& q) {
                return p.a != q.a ? p.a < q.a : p.b < q.b;
              });
    std::vector<Monomial> out;
    for (const Monomial& m : terms_) {
      if (!out.empty() && out.back().a == m.a && out.back().b == m.b) {
        out.back().coefficient += m.coefficient;
      } else {
        out.push_back(m);
      }
    }
    out.erase(std::remove_if(out.begin(), out.end(),
                             [&](const Monomial& m) {
                               return std::fabs(m.coefficient) <=
                                      absolute_tolerance;
                             }),
              out.end());
    terms_ = std::move(out);
  }
  const std::vector<Monomial>& monomials() const { return terms_; }
  // The value at x (x[0] must be 1).
  template <typename Vector>
  double Evaluate(const Vector& x) const {
    double value = 0.0;
    for (const Monomial& m : terms_) value += m.coefficient * x[m.a] * x[m.b];
    return value;
  }

 private:
  std::vector<Monomial> terms_;
};

}  // namespace internal
}  // namespace ceres_ik

#endif  // CERES_IK_INTERNAL_QUADRATIC_FORM_H_
