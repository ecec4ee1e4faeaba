#pragma once
// A small dense nonlinear program, the contract between formulations and backends:
//   min f(x)  s.t.  x_L <= x <= x_U,  c_L <= c(x) <= c_U.
// Formulations (strict, relaxed) implement it; backends (Ipopt, pattern search, COBYLA) solve
// it without knowing which formulation they see.
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::optimize {

struct NlpPoint {
  double f = 0;
  Eigen::VectorXd c;       // constraint values
  Eigen::VectorXd grad;    // df/dx (only when derivatives were asked for)
  Eigen::MatrixXd jac;     // dc/dx, m x n (likewise)
  // Gauss-Newton approximation of d2f/dx2 (n x n, positive semidefinite) when the Nlp has
  // gauss_newton() and derivatives were asked for; exact where the residual is zero.
  Eigen::MatrixXd hessian;
};

class Nlp {
 public:
  virtual ~Nlp() = default;
  virtual int variables() const = 0;
  virtual int constraints() const = 0;
  virtual const Eigen::VectorXd& lower() const = 0;
  virtual const Eigen::VectorXd& upper() const = 0;
  virtual const Eigen::VectorXd& constraint_lower() const = 0;
  virtual const Eigen::VectorXd& constraint_upper() const = 0;
  // Per-variable scale for derivative-free steps: the bound width, else the start range.
  virtual const Eigen::VectorXd& scale() const = 0;
  // True when f and c are differentiable almost everywhere with exact derivatives available.
  virtual bool smooth() const = 0;
  // Returns false when the point cannot be evaluated (e.g. singular mass matrix, repeated
  // eigenvalues for sensitivities). Thread-safe: formulations hold no mutable state.
  virtual bool Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const = 0;
  // f = |r(x)|^2 / 2 for a residual r: Evaluate with derivatives also fills NlpPoint::hessian.
  virtual bool gauss_newton() const { return false; }
  // f alone (no constraints), for derivative-free backends that can reject a point on f before
  // paying for c; false when the point cannot be evaluated. Default: Evaluate.
  virtual bool EvaluateObjective(const Eigen::VectorXd& x, double* f) const {
    NlpPoint p;
    if (!Evaluate(x, false, &p)) return false;
    *f = p.f;
    return true;
  }
};

// Sum of squared constraint and bound violations (the progressive barrier's h).
double Violation(const Nlp& nlp, const Eigen::VectorXd& x, const Eigen::VectorXd& c);

}  // namespace modeshaper::optimize
