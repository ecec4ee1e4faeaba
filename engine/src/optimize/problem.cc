#include "modeshaper/optimize/problem.h"

#include <cmath>
#include <sstream>

#include "modeshaper/error.h"
#include "modeshaper/optimize/nlp.h"

namespace modeshaper::optimize {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::string_view ToString(Formulation f) { return f == Formulation::kStrict ? "strict" : "relaxed"; }

std::string_view ToString(Norm n) {
  switch (n) {
    case Norm::kFrobenius: return "frobenius";
    case Norm::kOne: return "one";
    case Norm::kInfinity: return "infinity";
    case Norm::kTwo: return "two";
  }
  return "?";
}

bool IsSmooth(Norm n) { return n == Norm::kFrobenius || n == Norm::kTwo; }

void CheckPhiBelowTargets(const OptimizeProblem& p, const std::string& path) {
  double min_re = std::numeric_limits<double>::infinity();
  for (const auto& t : p.targets) min_re = std::min(min_re, t.eigenvalue.real());
  if (!(p.phi < min_re)) {
    throw JobError(ErrorCode::kInvalidSpec, path + "/phi",
                   "/phi = " + Num(p.phi) + ": must be below the real part of every target (least is " + Num(min_re) +
                       "), or the unspecified modes would not be the fast ones");
  }
}

void CheckProblem(const OptimizeProblem& p, const std::string& path) {
  if (!p.model) throw JobError(ErrorCode::kInvalidSpec, path + "/model", "no model");
  const int n = p.model->states();
  if (p.targets.empty()) throw JobError(ErrorCode::kInvalidSpec, path + "/targets", "/targets must not be empty");
  if (static_cast<int>(p.targets.size()) > n) {
    throw JobError(ErrorCode::kInvalidSpec, path + "/targets",
                   "/targets: " + std::to_string(p.targets.size()) + " eigenstates (conjugates included) for a model with " +
                       std::to_string(n) + " states");
  }
  for (std::size_t k = 0; k < p.targets.size(); ++k) {
    const auto& t = p.targets[k];
    if (t.eigenvector.size() != n) {
      throw JobError(ErrorCode::kInvalidSpec, path + "/targets",
                     "target eigenvector " + std::to_string(k) + " has " + std::to_string(t.eigenvector.size()) +
                         " entries, the model has " + std::to_string(n) + " states");
    }
    if (!(t.eigenvector.norm() > 0)) throw JobError(ErrorCode::kZeroEigenvector, path + "/targets", "a target eigenvector is zero");
  }
  if (!std::isfinite(p.phi)) throw JobError(ErrorCode::kNonFinite, path + "/phi", "/phi must be finite");
  if (p.design.empty()) throw JobError(ErrorCode::kInvalidSpec, path + "/bounds", "no design variables: every parameter is fixed");
  if (p.bounds.size() != p.design.size()) throw JobError(ErrorCode::kInternal, path + "/bounds", "bounds and design variables differ in number");
  for (std::size_t k = 0; k < p.design.size(); ++k) {
    const auto& b = p.bounds[k];
    const std::string name = p.model->parameters()[static_cast<std::size_t>(p.design[k])].name;
    if (!(b.lower <= b.upper)) {
      throw JobError(ErrorCode::kInvalidSpec, path + "/bounds",
                     "bounds of " + name + " contradict: lower " + Num(b.lower) + " > upper " + Num(b.upper));
    }
    if (!(std::isfinite(b.start_lower) && std::isfinite(b.start_upper) && b.start_lower <= b.start_upper &&
          b.start_lower >= b.lower && b.start_upper <= b.upper)) {
      throw JobError(ErrorCode::kInvalidSpec, path + "/bounds",
                     "start range of " + name + " [" + Num(b.start_lower) + ", " + Num(b.start_upper) +
                         "] must be finite and inside its bounds [" + Num(b.lower) + ", " + Num(b.upper) + "]");
    }
  }
  if (p.formulation == Formulation::kRelaxed && !(p.relaxed_eigenvalue_lower < p.phi)) {
    throw JobError(ErrorCode::kInvalidSpec, path + "/relaxed/eigenvalue_lower",
                   "/relaxed/eigenvalue_lower = " + Num(p.relaxed_eigenvalue_lower) + ": must be below phi");
  }
  if (!(p.relaxed_independence >= 0 && p.relaxed_independence < 1)) {
    throw JobError(ErrorCode::kInvalidSpec, path + "/relaxed/independence",
                   "/relaxed/independence = " + Num(p.relaxed_independence) + ": must be in [0, 1) (0 = off)");
  }
  if (!(p.phi_tolerance >= 0)) throw JobError(ErrorCode::kInvalidSpec, path + "/phi_tolerance", "/phi_tolerance must be >= 0");
}

void FullParametersInto(const OptimizeProblem& p, const Eigen::VectorXd& design_values, Eigen::VectorXd* full) {
  *full = p.nominal;
  for (std::size_t k = 0; k < p.design.size(); ++k) (*full)(p.design[k]) = design_values(static_cast<Eigen::Index>(k));
}

Eigen::VectorXd FullParameters(const OptimizeProblem& p, const Eigen::VectorXd& design_values) {
  Eigen::VectorXd full;
  FullParametersInto(p, design_values, &full);
  return full;
}

Eigen::VectorXd DesignValues(const OptimizeProblem& p, const Eigen::VectorXd& full) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(p.design.size()));
  for (std::size_t k = 0; k < p.design.size(); ++k) d(static_cast<Eigen::Index>(k)) = full(p.design[k]);
  return d;
}

double Violation(const Nlp& nlp, const Eigen::VectorXd& x, const Eigen::VectorXd& c) {
  double h = 0;
  auto add = [&h](double v, double lo, double hi) {
    if (v > hi) h += (v - hi) * (v - hi);
    if (v < lo) h += (lo - v) * (lo - v);
  };
  // The bounds fetched once: the virtual calls per element were 10 % of a pattern search poll.
  const Eigen::VectorXd &lower = nlp.lower(), &upper = nlp.upper();
  const Eigen::VectorXd &c_lower = nlp.constraint_lower(), &c_upper = nlp.constraint_upper();
  for (Eigen::Index i = 0; i < x.size(); ++i) add(x(i), lower(i), upper(i));
  for (Eigen::Index i = 0; i < c.size(); ++i) add(c(i), c_lower(i), c_upper(i));
  return h;
}

}  // namespace modeshaper::optimize
