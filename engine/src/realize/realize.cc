// Realisation by Ipopt: min objective(p) s.t. A~(p)_e = A~_target,e on every entry some
// parameter moves, lower <= p <= upper. Exact first derivatives from the model
// (Differentiate), limited-memory Hessian. Then a Gauss-Newton polish on the equalities over
// the parameters off their bounds. When that fails, the closest point min |A~(p) - target|^2
// within the bounds.
#include "modeshaper/realize/realize.h"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <mutex>
#include <random>

#include "optimize/dense_ma27.h"

namespace modeshaper::realize {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kTieBreak = 1e-8;
constexpr double kActiveTolerance = 1e-7;
constexpr int kPolishSteps = 8;

// Entries some parameter moves, and the sparsity of their derivatives (union over points).
struct Pattern {
  std::vector<int> entries;                       // row-major
  std::vector<std::pair<int, int>> nonzeros;      // (constraint, parameter)
};

Pattern BuildPattern(const models::PlantModel& m, const Eigen::VectorXd& base) {
  const int n = m.states(), np = m.parameter_count();
  std::mt19937_64 rng(0x7ea1);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  Eigen::MatrixXi seen = Eigen::MatrixXi::Zero(n * n, np);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd p = base;
    if (trial > 0)
      for (int i = 0; i < np; ++i) p(i) = (base(i) != 0.0 ? base(i) : 1.0) * u(rng);
    const auto d = m.Differentiate(p);
    for (int k = 0; k < d.jacobian.outerSize(); ++k)
      for (Eigen::SparseMatrix<double>::InnerIterator it(d.jacobian, k); it; ++it)
        if (it.value() != 0.0) seen(static_cast<int>(it.row()), static_cast<int>(it.col())) = 1;
  }
  Pattern pat;
  for (int e = 0; e < n * n; ++e) {
    if (seen.row(e).sum() == 0) continue;
    const int c = static_cast<int>(pat.entries.size());
    pat.entries.push_back(e);
    for (int q = 0; q < np; ++q)
      if (seen(e, q)) pat.nonzeros.emplace_back(c, q);
  }
  return pat;
}

double Scale(double base) { return std::max(std::abs(base), 1.0); }

class RealizeNlp : public Ipopt::TNLP {
 public:
  RealizeNlp(const RealizeProblem& p, const Pattern& pat, bool closest, Eigen::VectorXd start)
      : p_(p), pat_(pat), closest_(closest), x_(std::move(start)) {}

  const Eigen::VectorXd& solution() const { return x_; }
  Ipopt::SolverReturn status() const { return status_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = static_cast<Index>(p_.model->parameter_count());
    m = closest_ ? 0 : static_cast<Index>(pat_.entries.size());
    nnz_jac = closest_ ? 0 : static_cast<Index>(pat_.nonzeros.size());
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = std::isfinite(p_.lower(i)) ? p_.lower(i) : -2e19;
      xu[i] = std::isfinite(p_.upper(i)) ? p_.upper(i) : 2e19;
    }
    for (Index c = 0; c < m; ++c) gl[c] = gu[c] = Target(c);
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = x_(i);
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    if (closest_) {
      const Eigen::MatrixXd a = p_.model->ClosedLoop(v);
      f = 0.5 * (a - p_.target).squaredNorm() + kTieBreak * Change(v);
    } else {
      f = Effort(v);
    }
    return std::isfinite(f);
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    Eigen::VectorXd grad = closest_ ? Eigen::VectorXd(kTieBreak * ChangeGradient(v)) : EffortGradient(v);
    if (closest_) {
      const auto d = p_.model->Differentiate(v);
      const Eigen::MatrixXd r = d.a - p_.target;
      Eigen::VectorXd rv(r.size());
      for (Eigen::Index i = 0; i < r.rows(); ++i)
        for (Eigen::Index j = 0; j < r.cols(); ++j) rv(i * r.cols() + j) = r(i, j);
      grad += d.jacobian.transpose() * rv;
    }
    for (Index i = 0; i < n; ++i) g[i] = grad(i);
    return grad.allFinite();
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const Eigen::MatrixXd a = p_.model->ClosedLoop(Eigen::Map<const Eigen::VectorXd>(x, n));
    const auto cols = a.cols();
    for (Index c = 0; c < m; ++c) g[c] = a(pat_.entries[static_cast<std::size_t>(c)] / cols, pat_.entries[static_cast<std::size_t>(c)] % cols);
    return a.allFinite();
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index, Index nele, Index* irow, Index* jcol, Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele; ++k) {
        irow[k] = pat_.nonzeros[static_cast<std::size_t>(k)].first;
        jcol[k] = pat_.nonzeros[static_cast<std::size_t>(k)].second;
      }
      return true;
    }
    const Eigen::MatrixXd jac = Eigen::MatrixXd(p_.model->Differentiate(Eigen::Map<const Eigen::VectorXd>(x, n)).jacobian);
    for (Index k = 0; k < nele; ++k) {
      const auto [c, q] = pat_.nonzeros[static_cast<std::size_t>(k)];
      values[k] = jac(pat_.entries[static_cast<std::size_t>(c)], q);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

  // The objective, shared with the report.
  double Effort(const Eigen::VectorXd& v) const {
    if (p_.objective == Objective::kLeastChange) return Change(v);
    double k2 = 0;
    for (int i = p_.model->physical_count(); i < v.size(); ++i) k2 += v(i) * v(i);
    return 0.5 * k2 + kTieBreak * Change(v);
  }

 private:
  double Target(Index c) const {
    const int e = pat_.entries[static_cast<std::size_t>(c)];
    return p_.target(e / p_.target.cols(), e % p_.target.cols());
  }
  double Change(const Eigen::VectorXd& v) const {
    double s = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i) s += std::pow((v(i) - p_.base(i)) / Scale(p_.base(i)), 2);
    return 0.5 * s;
  }
  Eigen::VectorXd ChangeGradient(const Eigen::VectorXd& v) const {
    Eigen::VectorXd g(v.size());
    for (Eigen::Index i = 0; i < v.size(); ++i) g(i) = (v(i) - p_.base(i)) / std::pow(Scale(p_.base(i)), 2);
    return g;
  }
  Eigen::VectorXd EffortGradient(const Eigen::VectorXd& v) const {
    if (p_.objective == Objective::kLeastChange) return ChangeGradient(v);
    Eigen::VectorXd g = kTieBreak * ChangeGradient(v);
    for (int i = p_.model->physical_count(); i < v.size(); ++i) g(i) += v(i);
    return g;
  }

  const RealizeProblem& p_;
  const Pattern& pat_;
  bool closest_;
  Eigen::VectorXd x_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
};

std::string IpoptName(Ipopt::SolverReturn s) {
  switch (s) {
    case Ipopt::SUCCESS: return "success";
    case Ipopt::MAXITER_EXCEEDED: return "maxiter_exceeded";
    case Ipopt::STOP_AT_TINY_STEP: return "stop_at_tiny_step";
    case Ipopt::STOP_AT_ACCEPTABLE_POINT: return "stop_at_acceptable_point";
    case Ipopt::LOCAL_INFEASIBILITY: return "local_infeasibility";
    case Ipopt::RESTORATION_FAILURE: return "restoration_failure";
    case Ipopt::DIVERGING_ITERATES: return "diverging_iterates";
    case Ipopt::ERROR_IN_STEP_COMPUTATION: return "error_in_step_computation";
    case Ipopt::INVALID_NUMBER_DETECTED: return "invalid_number_detected";
    default: return "other_" + std::to_string(static_cast<int>(s));
  }
}

Ipopt::SolverReturn RunIpopt(Ipopt::SmartPtr<RealizeNlp> nlp, const RealizeOptions& o) {
  // MUMPS (Debian's sequential build) is not reentrant: hold the engine's MUMPS lock for the
  // application's whole life (optimize/dense_ma27.h), as the optimize kind does, since realize
  // and optimize jobs run side by side in the server. (The dense solver is not used here: on
  // realize's redundant entry equalities it ended in restoration_failure where MUMPS does not.)
  std::lock_guard<std::mutex> lock(optimize::internal::MumpsMutex());
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-10);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-12);
  app->Options()->SetIntegerValue("max_iter", o.max_iterations);
  if (app->Initialize() != Ipopt::Solve_Succeeded) return Ipopt::INTERNAL_ERROR;
  app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  app = nullptr;
  return nlp->status();
}

double Residual(const RealizeProblem& p, const Eigen::VectorXd& v) {
  return (p.model->ClosedLoop(v) - p.target).cwiseAbs().maxCoeff();
}

// Minimum-norm Gauss-Newton steps on the equalities over the parameters off their bounds.
Eigen::VectorXd Polish(const RealizeProblem& p, const Pattern& pat, Eigen::VectorXd v) {
  const int np = p.model->parameter_count();
  for (int it = 0; it < kPolishSteps; ++it) {
    const auto d = p.model->Differentiate(v);
    const Eigen::MatrixXd jac(d.jacobian);
    std::vector<int> freeq;
    for (int q = 0; q < np; ++q) {
      const double tol = kActiveTolerance * Scale(v(q));
      if (v(q) - p.lower(q) > tol && p.upper(q) - v(q) > tol) freeq.push_back(q);
    }
    Eigen::MatrixXd j(static_cast<Eigen::Index>(pat.entries.size()), static_cast<Eigen::Index>(freeq.size()));
    Eigen::VectorXd r(static_cast<Eigen::Index>(pat.entries.size()));
    for (std::size_t c = 0; c < pat.entries.size(); ++c) {
      const int e = pat.entries[c];
      r(static_cast<Eigen::Index>(c)) = d.a(e / d.a.cols(), e % d.a.cols()) - p.target(e / d.a.cols(), e % d.a.cols());
      for (std::size_t k = 0; k < freeq.size(); ++k) j(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(k)) = jac(e, freeq[k]);
    }
    if (r.cwiseAbs().maxCoeff() < 1e-14) break;
    const Eigen::VectorXd step = j.completeOrthogonalDecomposition().solve(-r);
    Eigen::VectorXd trial = v;
    for (std::size_t k = 0; k < freeq.size(); ++k) trial(freeq[k]) += step(static_cast<Eigen::Index>(k));
    trial = trial.cwiseMax(p.lower).cwiseMin(p.upper);
    if (!(Residual(p, trial) < Residual(p, v))) break;
    v = trial;
  }
  return v;
}

}  // namespace

RealizeReport Realize(const RealizeProblem& p, const RealizeOptions& o) {
  RealizeReport r;
  const Pattern pat = BuildPattern(*p.model, p.base);
  const int n = p.model->states();
  // Entries no parameter moves must already agree.
  const Eigen::MatrixXd a0 = p.model->ClosedLoop(p.base);
  std::vector<char> moved(static_cast<std::size_t>(n * n), 0);
  for (int e : pat.entries) moved[static_cast<std::size_t>(e)] = 1;
  for (int e = 0; e < n * n; ++e)
    if (!moved[static_cast<std::size_t>(e)] && std::abs(a0(e / n, e % n) - p.target(e / n, e % n)) > o.tolerance)
      r.mismatched_fixed_entries.push_back(e);
  const Eigen::VectorXd start = p.base.cwiseMax(p.lower).cwiseMin(p.upper);
  Ipopt::SmartPtr<RealizeNlp> nlp = new RealizeNlp(p, pat, false, start);
  Ipopt::SolverReturn st = Ipopt::LOCAL_INFEASIBILITY;
  if (r.mismatched_fixed_entries.empty()) st = RunIpopt(nlp, o);
  Eigen::VectorXd v = r.mismatched_fixed_entries.empty() ? Polish(p, pat, nlp->solution()) : start;
  r.ipopt_status = IpoptName(st);
  if (!(Residual(p, v) <= o.tolerance)) {
    Ipopt::SmartPtr<RealizeNlp> closest = new RealizeNlp(p, pat, true, v.allFinite() ? v : start);
    RunIpopt(closest, o);
    const Eigen::VectorXd c = closest->solution();
    if (Residual(p, c) < Residual(p, v) || !v.allFinite()) v = c;
    r.ipopt_status += ", closest point: " + IpoptName(closest->status());
  }
  r.parameters = v;
  r.a = p.model->ClosedLoop(v);
  r.residual = Residual(p, v);
  r.objective = nlp->Effort(v);
  for (int i = p.model->physical_count(); i < v.size(); ++i) r.gain_effort += v(i) * v(i);
  for (int q = 0; q < v.size(); ++q) {
    const double tol = kActiveTolerance * Scale(v(q));
    if (std::isfinite(p.lower(q)) && v(q) - p.lower(q) <= tol) r.active.push_back({q, false});
    if (std::isfinite(p.upper(q)) && p.upper(q) - v(q) <= tol) r.active.push_back({q, true});
  }
  if (r.residual <= o.tolerance) {
    r.status = SolveStatus::kConverged;
    r.message = "A~(p) reproduces the target to " + std::to_string(r.residual);
  } else {
    r.status = SolveStatus::kInfeasible;
    r.message = r.mismatched_fixed_entries.empty()
                    ? "no parameters within the bounds reproduce the target; the closest found misses by " + std::to_string(r.residual)
                    : "the target differs from the model on " + std::to_string(r.mismatched_fixed_entries.size()) +
                          " entries no parameter moves; the closest design misses by " + std::to_string(r.residual);
  }
  return r;
}

}  // namespace modeshaper::realize
