// NLopt COBYLA: derivative-free, linear approximations of f and c in a trust region.
#include <nlopt.hpp>

#include <cmath>

#include "optimize/backends.h"

namespace modeshaper::optimize::internal {
namespace {

struct Callbacks {
  const Nlp* nlp;
  const StopWatch* watch;
  nlopt::opt* opt;
  PointCache cache;
  std::vector<std::pair<int, double>> rows;  // constraint index, sign: sign * (c - bound) <= 0
};

Eigen::VectorXd Point(const double* x, unsigned n) { return Eigen::Map<const Eigen::VectorXd>(x, n); }

double Objective(unsigned n, const double* x, double*, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  if (cb->watch->ShouldStop()) cb->opt->force_stop();
  const NlpPoint* p = cb->cache.Get(Point(x, n), false);
  return p != nullptr ? p->f : HUGE_VAL;
}

void Constraints(unsigned m, double* result, unsigned n, const double* x, double*, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  const NlpPoint* p = cb->cache.Get(Point(x, n), false);
  for (unsigned i = 0; i < m; ++i) {
    const auto [k, sign] = cb->rows[i];
    const double bound = sign > 0 ? cb->nlp->constraint_upper()(k) : cb->nlp->constraint_lower()(k);
    result[i] = p != nullptr ? sign * (p->c(k) - bound) : HUGE_VAL;
  }
}

std::string RawStatus(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "NLOPT_SUCCESS";
    case nlopt::STOPVAL_REACHED: return "NLOPT_STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "NLOPT_FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "NLOPT_XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "NLOPT_MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "NLOPT_MAXTIME_REACHED";
    case nlopt::ROUNDOFF_LIMITED: return "NLOPT_ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "NLOPT_FORCED_STOP";
    case nlopt::OUT_OF_MEMORY: return "NLOPT_OUT_OF_MEMORY";
    case nlopt::INVALID_ARGS: return "NLOPT_INVALID_ARGS";
    default: return "NLOPT_FAILURE";
  }
}

SolveStatus MapStatus(nlopt::result r, const StopWatch& watch) {
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
    case nlopt::ROUNDOFF_LIMITED: return SolveStatus::kConverged;
    case nlopt::MAXEVAL_REACHED: return SolveStatus::kIterationLimit;
    case nlopt::MAXTIME_REACHED: return SolveStatus::kTimedOut;
    case nlopt::FORCED_STOP: return watch.StopStatus();
    default: return SolveStatus::kDiverged;
  }
}

class CobylaBackend : public Backend {
 public:
  BackendKind kind() const override { return BackendKind::kCobyla; }
  Capabilities capabilities() const override { return {false, true}; }

 protected:
  void DoSolve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options, const JobContext& ctx,
               SolverResult* result) const override {
    const CobylaOptions& o = options.cobyla;
    const int n = nlp.variables();
    StopWatch watch(ctx, options.time_limit_s);
    nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(n));
    Callbacks cb{&nlp, &watch, &opt, PointCache(nlp), {}};
    for (int k = 0; k < nlp.constraints(); ++k) {
      if (std::isfinite(nlp.constraint_upper()(k))) cb.rows.emplace_back(k, 1.0);
      if (std::isfinite(nlp.constraint_lower()(k))) cb.rows.emplace_back(k, -1.0);
    }
    auto vec = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
    opt.set_lower_bounds(vec(nlp.lower()));
    opt.set_upper_bounds(vec(nlp.upper()));
    opt.set_min_objective(Objective, &cb);
    if (!cb.rows.empty()) {
      opt.add_inequality_mconstraint(Constraints, &cb, std::vector<double>(cb.rows.size(), 1e-10));
    }
    opt.set_initial_step(vec(o.initial_step * nlp.scale()));
    opt.set_xtol_rel(o.xtol_rel);
    opt.set_ftol_rel(o.ftol_rel);
    opt.set_maxeval(o.max_evaluations > 0 ? o.max_evaluations : 2000 * n);
    if (options.time_limit_s > 0) opt.set_maxtime(options.time_limit_s);
    std::vector<double> x = vec(x0.cwiseMax(nlp.lower()).cwiseMin(nlp.upper()));
    double f = 0;
    nlopt::result r = nlopt::FAILURE;
    try {
      r = opt.optimize(x, f);
    } catch (const nlopt::forced_stop&) {
      r = nlopt::FORCED_STOP;
    } catch (const nlopt::roundoff_limited&) {
      r = nlopt::ROUNDOFF_LIMITED;
    } catch (const std::bad_alloc&) {
      r = nlopt::OUT_OF_MEMORY;
    } catch (const std::exception&) {
      r = nlopt::FAILURE;
    }
    result->raw_status = RawStatus(r);
    result->status = MapStatus(r, watch);
    result->x = Point(x.data(), static_cast<unsigned>(n));
    result->evaluations = cb.cache.evaluations();
    result->iterations = opt.get_numevals();
    NlpPoint p;
    if (nlp.Evaluate(result->x, false, &p)) {
      result->f = p.f;
      result->violation = Violation(nlp, result->x, p.c);
    } else {
      result->f = HUGE_VAL;
      result->status = SolveStatus::kDiverged;
    }
    result->details = CobylaDetails{static_cast<int>(r)};
  }
};

}  // namespace

std::unique_ptr<Backend> MakeCobylaBackend() { return std::make_unique<CobylaBackend>(); }

}  // namespace modeshaper::optimize::internal
