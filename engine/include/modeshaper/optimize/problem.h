#pragma once
// The optimisation variant of Dual-Domain Eigenstate Factorization (thesis ch. VI): what is
// asked, independent of any solver. Strict (eq. 90) and relaxed (eq. 92) formulations over the
// parameters of a plant model (the free entries of an affine A~, or physical parameters and
// gains), with per-parameter bounds and a limit phi on the unspecified eigenvalues (eq. 89).
#include <complex>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/models/plant_model.h"

namespace modeshaper::optimize {

enum class Formulation { kStrict, kRelaxed };
// Matrix norm of the residual A~X - X Lambda (appendix B): Frobenius, largest column sum,
// largest row sum, largest singular value.
enum class Norm { kFrobenius, kOne, kInfinity, kTwo };

std::string_view ToString(Formulation f);
std::string_view ToString(Norm n);
// Frobenius and 2 are differentiable wherever the residual is non-zero (2: with a simple top
// singular value); 1 and infinity are piecewise smooth and served by derivative-free backends.
bool IsSmooth(Norm n);

// One specified eigenstate; complex targets are given once and their conjugates are added by
// the reader.
struct Target {
  std::complex<double> eigenvalue;
  Eigen::VectorXcd eigenvector;  // all N states
};

// Bounds of one design variable and the range its random starts are drawn from (the thesis
// draws starts from Table II's tight ranges even when the loose bounds apply).
struct VariableBound {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double start_lower = 0, start_upper = 0;
};

struct OptimizeProblem {
  std::shared_ptr<const models::PlantModel> model;
  Eigen::VectorXd nominal;              // full parameter vector; fixed parameters keep these values
  std::vector<int> design;              // model parameter indices that are design variables
  std::vector<VariableBound> bounds;    // one per design variable
  std::vector<Target> targets;          // X~, Lambda~ (conjugates included)
  double phi = 0;                       // eq. 89: max Re lambda_k < phi over unspecified k
  Formulation formulation = Formulation::kStrict;
  Norm norm = Norm::kFrobenius;
  double phi_tolerance = 1e-6;          // phi counts as met when max Re lambda_k <= phi + this
  double relaxed_eigenvalue_lower = -10;  // eq. 92: box for the free real eigenvalues
  // Relaxed: log det(X^H X) >= log(this) over all eigenvector columns (targets and free ones,
  // each normalised), so the free columns cannot collapse onto one eigenvector; 0 = off (eq. 92).
  double relaxed_independence = 0;
};

// Checks the problem's internal consistency (sizes, finite phi, bounds) and throws JobError
// naming `path` + the field; the solvers call it.
void CheckProblem(const OptimizeProblem& p, const std::string& path);
// The optimize job's rule that phi lies below every target's real part (so the unspecified
// modes are the fast ones). The spec reader applies it; an epsilon-constraint sweep over J2
// (pareto) deliberately goes past it.
void CheckPhiBelowTargets(const OptimizeProblem& p, const std::string& path);

// The full parameter vector for given design-variable values.
Eigen::VectorXd FullParameters(const OptimizeProblem& p, const Eigen::VectorXd& design_values);
// The same into an existing vector (no allocation once `full` has its size).
void FullParametersInto(const OptimizeProblem& p, const Eigen::VectorXd& design_values, Eigen::VectorXd* full);
Eigen::VectorXd DesignValues(const OptimizeProblem& p, const Eigen::VectorXd& full);

}  // namespace modeshaper::optimize
