// Ipopt (interior point) with exact first derivatives and an L-BFGS Hessian.
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>
#include <coin/IpUtils.hpp>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <mutex>

#include "optimize/backends.h"
#include "optimize/dense_ma27.h"

// Ipopt 3.11 times every step of its algorithm (TimedTask: CpuTime() and SysTime() at each
// start and end, ~700 calls per iteration) with getrusage(RUSAGE_SELF), a system call that sums
// the CPU time of every thread of the process: ~0.5 us each, ~3 ms of a 7 ms strict trial. These
// definitions take the place of libipopt's exported ones (its calls go through the PLT and the
// program's definition comes first in symbol lookup; ipopt_backend_test checks that they are
// the ones in effect). CpuTime reads the monotonic clock (vDSO, no system call): Ipopt uses it
// for its timing statistics and for max_cpu_time, which we set to the solve's time limit, a
// wall-clock limit that the StopWatch enforces as well (process CPU time was also the wrong
// measure for one trial among several threads). SysTime, used only in the statistics, is 0.
// The iterates do not depend on either.
namespace Ipopt {
__attribute__((visibility("default"))) Number CpuTime() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<Number>(t.tv_sec) + 1e-9 * static_cast<Number>(t.tv_nsec);
}
__attribute__((visibility("default"))) Number SysTime() { return 0; }
}  // namespace Ipopt

namespace modeshaper::optimize::internal {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr double kIpoptInf = 1e20;

double Finite(double v) { return std::isfinite(v) ? v : (v > 0 ? kIpoptInf : -kIpoptInf); }

class NlpAdapter : public Ipopt::TNLP {
 public:
  NlpAdapter(const Nlp& nlp, const Eigen::VectorXd& x0, const StopWatch& watch, bool gauss_newton,
             const IpoptOptions& o)
      : nlp_(nlp), x0_(x0), watch_(watch), cache_(nlp), gauss_newton_(gauss_newton), o_(o) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = nlp_.variables();
    m = nlp_.constraints();
    nnz_jac_g = n * m;  // dense: the problems are small
    nnz_h_lag = gauss_newton_ ? n * (n + 1) / 2 : 0;  // dense lower triangle
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = Finite(nlp_.lower()(i));
      x_u[i] = Finite(nlp_.upper()(i));
    }
    for (Index i = 0; i < m; ++i) {
      g_l[i] = Finite(nlp_.constraint_lower()(i));
      g_u[i] = Finite(nlp_.constraint_upper()(i));
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (init_x)
      for (Index i = 0; i < n; ++i) x[i] = x0_(i);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    const NlpPoint* p = cache_.Get(Map(x, n), false);
    if (p == nullptr) return false;
    f = p->f;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    const NlpPoint* p = cache_.Get(Map(x, n), true);
    if (p == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(g, n) = p->grad;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const NlpPoint* p = cache_.Get(Map(x, n), false);
    if (p == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(g, m) = p->c;
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      for (Index i = 0; i < m; ++i)
        for (Index j = 0; j < n; ++j) {
          rows[i * n + j] = i;
          cols[i * n + j] = j;
        }
      return true;
    }
    const NlpPoint* p = cache_.Get(Map(x, n), true);
    if (p == nullptr) return false;
    for (Index i = 0; i < m; ++i)
      for (Index j = 0; j < n; ++j) values[i * n + j] = p->jac(i, j);
    return true;
  }

  // Gauss-Newton: obj_factor Re(Jr^H Jr); the constraints' curvature is taken as zero (the
  // linear ones have none; the eigenvalues' is not available).
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* values) override {
    if (!gauss_newton_) return false;
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j, ++k) {
          rows[k] = i;
          cols[k] = j;
        }
      return true;
    }
    const NlpPoint* p = cache_.Get(Map(x, n), true);
    if (p == nullptr || p->hessian.rows() != n) return false;
    Index k = 0;
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * p->hessian(i, j);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_l, const Number* z_u, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Map(x, n);
    z_l_ = Map(z_l, n);
    z_u_ = Map(z_u, n);
    lambda_ = m > 0 ? Eigen::VectorXd(Map(lambda, m)) : Eigen::VectorXd();
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj, Number inf_pr, Number, Number, Number,
                             Number, Number, Number, Index ls_trials, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (watch_.ShouldStop()) return false;  // false asks Ipopt to stop: the job's cancel flag or deadline
    // Stall rule: feasible, and f has fallen by less than stall_tolerance (relative) over the
    // last stall_iterations iterations. Ipopt's own tests never fire on the flat, degenerate
    // valleys of these problems (relaxed: eigenvector scale; under-actuated: active phi).
    if (mode != Ipopt::RegularMode) return true;
    // Crawl rule: Ipopt creeping along a nonsmooth edge of the eigenvalue constraint (tiny,
    // backtracked steps, slightly infeasible) until max_iter; the polish finishes such points.
    crawl_.push_back(ls_trials >= o_.crawl_line_search_trials);
    const auto w = static_cast<std::size_t>(std::max(o_.crawl_window, 0));
    if (w > 0 && crawl_.size() >= w && std::count(crawl_.end() - static_cast<std::ptrdiff_t>(w), crawl_.end(), 1) >= o_.crawl_count) {
      crawling_ = true;
      return false;
    }
    if (o_.stall_iterations <= 0) return true;
    const bool feasible = inf_pr <= o_.constraint_tolerance;
    history_.push_back(feasible ? obj : std::numeric_limits<double>::quiet_NaN());
    const auto k = static_cast<std::size_t>(o_.stall_iterations);
    if (history_.size() <= k || !feasible) return true;
    const double before = history_[history_.size() - 1 - k];
    if (std::isnan(before)) return true;
    if (before - obj <= o_.stall_tolerance * std::max(std::abs(obj), 1e-300)) {
      stalled_ = true;
      return false;
    }
    return true;
  }
  bool stalled() const { return stalled_; }
  bool crawling() const { return crawling_; }

  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& z_lower() const { return z_l_; }
  const Eigen::VectorXd& z_upper() const { return z_u_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }
  int evaluations() const { return cache_.evaluations(); }
  int iterations() const { return iterations_; }

 private:
  static Eigen::VectorXd Map(const Number* x, Index n) { return Eigen::Map<const Eigen::VectorXd>(x, n); }

  const Nlp& nlp_;
  Eigen::VectorXd x0_;
  const StopWatch& watch_;
  PointCache cache_;
  bool gauss_newton_;
  const IpoptOptions& o_;
  std::vector<double> history_;  // f per regular iteration, NaN when infeasible
  bool stalled_ = false;
  std::vector<char> crawl_;
  bool crawling_ = false;
  Eigen::VectorXd x_, z_l_, z_u_, lambda_;
  int iterations_ = 0;
};

SolveStatus MapStatus(Ipopt::ApplicationReturnStatus s, const StopWatch& watch) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level: return SolveStatus::kConverged;
    case Ipopt::Infeasible_Problem_Detected: return SolveStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded: return SolveStatus::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded: return SolveStatus::kTimedOut;
    case Ipopt::User_Requested_Stop: return watch.StopStatus();
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Feasible_Point_Found: return SolveStatus::kConverged;
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return SolveStatus::kDiverged;
    default: return SolveStatus::kDiverged;
  }
}

std::string RawStatus(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt_status_" + std::to_string(static_cast<int>(s));
  }
}

void SetOptions(Ipopt::OptionsList& opts, const IpoptOptions& o, bool gauss_newton, double time_limit_s) {
  opts.SetIntegerValue("print_level", o.output_file.empty() ? 0 : 5);
  opts.SetStringValue("sb", "yes");
  if (!o.output_file.empty()) {
    opts.SetStringValue("output_file", o.output_file);
    opts.SetIntegerValue("file_print_level", 5);
  }
  if (gauss_newton) {
    opts.SetStringValue("hessian_approximation", "exact");
  } else {
    opts.SetStringValue("hessian_approximation", "limited-memory");
    opts.SetIntegerValue("limited_memory_max_history", o.lbfgs_memory);
  }
  opts.SetNumericValue("tol", o.tolerance);
  opts.SetNumericValue("constr_viol_tol", o.constraint_tolerance);
  opts.SetIntegerValue("max_iter", o.max_iterations);
  opts.SetNumericValue("acceptable_tol", o.acceptable_tolerance);
  opts.SetIntegerValue("acceptable_iter", o.acceptable_iterations);
  // An acceptable stop must still be feasible to the same tolerance as a regular one (Ipopt's
  // default would accept 1e-2): the polish that follows keeps, but does not restore, feasibility.
  opts.SetNumericValue("acceptable_constr_viol_tol", o.constraint_tolerance);
  opts.SetStringValue("mu_strategy", "adaptive");
  opts.SetStringValue("mu_oracle", o.mu_oracle == IpoptOptions::MuOracle::kProbing ? "probing" : "quality-function");
  if (time_limit_s > 0) opts.SetNumericValue("max_cpu_time", time_limit_s);
  if (o.derivative_test) {
    opts.SetStringValue("derivative_test", "first-order");
    opts.SetNumericValue("derivative_test_perturbation", 1e-7);
    opts.SetNumericValue("derivative_test_tol", 1e-4);
  }
}

// An initialized application for the dense KKT solver. Creating one registers Ipopt's few
// hundred options and Initialize() reads them; a thread keeps its last application and reuses
// it while the options are the same (OptimizeTNLP builds a fresh algorithm, data and NLP
// adapter on every call, so nothing of the previous solve carries over; the application keeps
// the previous solve's objects, unused, until the next call or the thread's exit). Solves with
// a log file or the derivative checker get an application of their own.
Ipopt::SmartPtr<Ipopt::IpoptApplication> DenseApplication(const IpoptOptions& o, bool gauss_newton, double time_limit_s,
                                                          Ipopt::ApplicationReturnStatus* status) {
  const bool reusable = o.output_file.empty() && !o.derivative_test;
  // The key is the option list SetOptions writes, so it cannot drift from what it sets.
  Ipopt::OptionsList wanted;
  SetOptions(wanted, o, gauss_newton, time_limit_s);
  std::string key;
  wanted.PrintList(key);
  struct Cached {
    std::string key;
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  };
  thread_local Cached cached;
  if (reusable && Ipopt::IsValid(cached.app) && cached.key == key) {
    *status = Ipopt::Solve_Succeeded;
    return cached.app;
  }
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  SetOptions(*app->Options(), o, gauss_newton, time_limit_s);
  UseDenseMa27(*app->Options());
  *status = app->Initialize();
  if (reusable && *status == Ipopt::Solve_Succeeded) {
    cached.key = key;
    cached.app = app;
  }
  return app;
}

class IpoptBackend : public Backend {
 public:
  BackendKind kind() const override { return BackendKind::kIpopt; }
  Capabilities capabilities() const override { return {true, true}; }

 protected:
  void DoSolve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options, const JobContext& ctx,
               SolverResult* result) const override {
    const IpoptOptions& o = options.ipopt;
    StopWatch watch(ctx, options.time_limit_s);
    const bool gauss_newton = o.hessian == IpoptOptions::Hessian::kGaussNewton && nlp.gauss_newton();
    Ipopt::SmartPtr<NlpAdapter> adapter = new NlpAdapter(nlp, x0, watch, gauss_newton, o);
    Ipopt::ApplicationReturnStatus s;
    if (nlp.variables() + nlp.constraints() <= kDenseMa27MaxOrder) {
      // KKT systems of this size go to the dense LDL^T behind Ipopt's MA27 entry points
      // (dense_ma27.h): reentrant and without MUMPS' per-call overhead. The application is
      // reused by the thread's next solve with the same options (see DenseApplication).
      Ipopt::SmartPtr<Ipopt::IpoptApplication> app = DenseApplication(o, gauss_newton, options.time_limit_s, &s);
      if (s == Ipopt::Solve_Succeeded) s = app->OptimizeTNLP(adapter);
    } else {
      // Ipopt 3.11 with Debian's sequential MUMPS is not reentrant (two concurrent solves
      // crashed here): one MUMPS solve at a time.
      // The application (and its MUMPS instance, JOB = -2 on destruction) is released inside
      // the lock too: a concurrent release aborted MUMPS ("Instance Error 1 in DMUMPS_F77").
      std::lock_guard<std::mutex> lock(MumpsMutex());
      Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
      SetOptions(*app->Options(), o, gauss_newton, options.time_limit_s);
      s = app->Initialize();
      if (s == Ipopt::Solve_Succeeded) s = app->OptimizeTNLP(adapter);
      app = nullptr;
    }
    result->raw_status = RawStatus(s);
    result->status = MapStatus(s, watch);
    if (s == Ipopt::User_Requested_Stop && adapter->stalled() && !watch.ShouldStop()) {
      result->raw_status = "stalled";
      result->status = SolveStatus::kConverged;
    }
    if (s == Ipopt::User_Requested_Stop && adapter->crawling() && !watch.ShouldStop()) {
      result->raw_status = "crawling";
      result->status = SolveStatus::kIterationLimit;
    }
    result->x = adapter->x().size() == x0.size() ? adapter->x() : x0;
    result->evaluations = adapter->evaluations();
    result->iterations = adapter->iterations();
    NlpPoint p;
    if (nlp.Evaluate(result->x, false, &p)) {
      result->f = p.f;
      result->violation = Violation(nlp, result->x, p.c);
    } else {
      result->f = std::numeric_limits<double>::infinity();
      result->status = SolveStatus::kDiverged;
    }
    IpoptDetails d;
    d.status = static_cast<int>(s);
    d.iterations = adapter->iterations();
    d.z_lower = adapter->z_lower();
    d.z_upper = adapter->z_upper();
    d.lambda = adapter->lambda();
    result->details = d;
  }
};

}  // namespace

std::unique_ptr<Backend> MakeIpoptBackend() { return std::make_unique<IpoptBackend>(); }

}  // namespace modeshaper::optimize::internal
