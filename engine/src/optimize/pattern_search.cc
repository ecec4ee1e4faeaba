// Pattern search (generalised pattern search / MADS-style) for an Nlp with bounds and general
// constraints. Variables are scaled to their bound width (MATLAB's ScaleMesh); poll points
// outside the box are moved onto it (bounds are never violated); the general constraints are
// handled by the extreme barrier (infeasible = +inf, with a phase one from an infeasible start)
// or the progressive barrier of Audet & Dennis (2009), with violation h = sum of squares.
// Variables the Nlp can minimise in closed form given the others (variable_projection.h) are
// not polled; a search step (GPS/MADS theory's, MATLAB's SearchFcn) sets them to that minimiser
// at the start and whenever a poll moved an incumbent. At a final point the poll is stationary
// in the polled variables and the projected ones are optimal given them. Where only feasible
// points can be taken (a feasible incumbent, out of phase one, no infeasible point acceptable
// under the barrier) a point is evaluated in f first and rejected without c when f does not
// beat the feasible incumbent's: the same decisions as a full evaluation, with less work.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "optimize/backends.h"
#include "optimize/variable_projection.h"

namespace modeshaper::optimize::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Candidate {
  Eigen::VectorXd x;
  double f = kInf, h = kInf;
  bool ok = false;
};

// 2n positive spanning set: +-e_i, or +-columns of a random Householder reflection (an
// orthonormal basis, OrthoMADS-style).
Eigen::MatrixXd PollDirections(int n, PatternSearchOptions::Poll poll, std::mt19937_64* rng) {
  Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(n, n);
  if (poll == PatternSearchOptions::Poll::kMadsOrthogonal) {
    std::normal_distribution<double> normal;
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = normal(*rng);
    basis -= 2.0 * v * v.transpose() / v.squaredNorm();
  }
  Eigen::MatrixXd d(n, 2 * n);
  d << basis, -basis;
  return d;
}

class Search {
 public:
  // `polled`: the variables the poll moves (all but the projected ones).
  Search(const Nlp& nlp, int max_evals, const VariableProjection* projection, std::vector<int> polled)
      : nlp_(nlp), max_evals_(max_evals), projection_(projection), polled_(std::move(polled)) {}

  // `reject_from`: a value of f from which on the point cannot be taken (set only when no
  // infeasible point can be either); f is then evaluated first (Nlp::EvaluateObjective, no
  // constraints) and the point returned rejected (not ok) without c when f >= *reject_from.
  // It still counts one evaluation. When f cannot be evaluated alone the full evaluation
  // decides.
  Candidate Evaluate(const Eigen::VectorXd& x, const double* reject_from = nullptr) {
    Candidate c;
    c.x = x;
    ++evaluations_;
    if (double f; reject_from != nullptr && nlp_.EvaluateObjective(x, &f) && !(f < *reject_from)) return c;
    if (!nlp_.Evaluate(c.x, false, &point_)) return c;
    c.ok = true;
    c.f = point_.f;
    c.h = Violation(nlp_, c.x, point_.c);
    return c;
  }

  // The point with its projected variables at their minimiser; false when there is no
  // projection, it fails, or it changes nothing.
  bool Project(const Eigen::VectorXd& x, Eigen::VectorXd* out) const {
    if (projection_ == nullptr) return false;
    *out = x;
    return projection_->Project(out) && *out != x;
  }

  bool Exhausted() const { return evaluations_ >= max_evals_; }
  int evaluations() const { return evaluations_; }

  // The poll point center + mesh * dir (dir over the polled variables), snapped onto the box.
  Eigen::VectorXd Poll(const Eigen::VectorXd& center, const Eigen::VectorXd& dir, double mesh) const {
    Eigen::VectorXd x = center;
    for (std::size_t k = 0; k < polled_.size(); ++k) {
      const int i = polled_[k];
      const double d = dir(static_cast<Eigen::Index>(k));
      if (d != 0) x(i) = std::clamp(center(i) + mesh * d * nlp_.scale()(i), nlp_.lower()(i), nlp_.upper()(i));
    }
    return x;
  }

 private:
  const Nlp& nlp_;
  int max_evals_;
  const VariableProjection* projection_;
  std::vector<int> polled_;
  int evaluations_ = 0;
  NlpPoint point_;  // reused: its vectors keep their storage between evaluations
};

class PatternSearch : public Backend {
 public:
  BackendKind kind() const override { return BackendKind::kPatternSearch; }
  Capabilities capabilities() const override { return {false, true}; }

 protected:
  void DoSolve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options, const JobContext& ctx,
               SolverResult* result) const override {
    const PatternSearchOptions& o = options.pattern;
    const std::unique_ptr<VariableProjection> projection =
        o.variable_projection ? MakeVariableProjection(nlp) : nullptr;
    std::vector<char> skip(static_cast<std::size_t>(nlp.variables()), 0);
    if (projection) for (int i : projection->projected()) skip[static_cast<std::size_t>(i)] = 1;
    std::vector<int> polled;
    for (int i = 0; i < nlp.variables(); ++i)
      if (!skip[static_cast<std::size_t>(i)]) polled.push_back(i);
    const int n = static_cast<int>(polled.size());  // MATLAB's budgets count the polled variables
    const int max_evals = o.max_evaluations > 0 ? o.max_evaluations : 2000 * n;
    const int max_iter = o.max_iterations > 0 ? o.max_iterations : 100 * n;
    StopWatch watch(ctx, options.time_limit_s);
    Search s(nlp, max_evals, projection.get(), polled);
    std::mt19937_64 rng(o.seed);
    const bool progressive = o.barrier == PatternSearchOptions::Barrier::kProgressive;

    Eigen::VectorXd x_start = x0.cwiseMax(nlp.lower()).cwiseMin(nlp.upper());
    if (Eigen::VectorXd projected; s.Project(x_start, &projected)) x_start = projected;
    Candidate start = s.Evaluate(x_start);
    PatternSearchDetails details;
    // Incumbents: best feasible, and (progressive barrier, or phase one) best infeasible.
    Candidate feasible, infeasible;
    if (start.ok && start.h == 0) feasible = start;
    else infeasible = start;
    bool phase_one = !progressive && !(start.ok && start.h == 0);
    details.phase_one = phase_one;
    double h_max = start.ok ? start.h : kInf;

    double mesh = o.initial_mesh;
    int iter = 0;
    int last_success = -1;
    SolveStatus status = SolveStatus::kNotSet;
    Eigen::MatrixXd dirs = PollDirections(n, o.poll, &rng);
    // Incumbent values after each poll, for the stall rule.
    struct Progress {
      double feasible_f, infeasible_h, infeasible_f;
    };
    std::vector<Progress> history;
    auto progress = [&] {
      return Progress{feasible.ok ? feasible.f : kInf, infeasible.ok ? infeasible.h : kInf, infeasible.ok ? infeasible.f : kInf};
    };
    auto fell = [&](double before, double now) {
      if (!(now < before)) return false;
      if (!std::isfinite(before)) return true;
      return before - now > o.stall_tolerance * std::abs(before);
    };
    auto stalled = [&] {
      const int k = o.stall_iterations;
      if (k <= 0 || static_cast<int>(history.size()) <= k) return false;
      const Progress& a = history[history.size() - 1 - static_cast<std::size_t>(k)];
      const Progress b = progress();
      return !fell(a.feasible_f, b.feasible_f) && !fell(a.infeasible_h, b.infeasible_h) && !fell(a.infeasible_f, b.infeasible_f);
    };
    history.push_back(progress());
    while (true) {
      if (mesh < o.mesh_tolerance) { status = SolveStatus::kConverged; result->raw_status = "mesh_tolerance"; break; }
      if (stalled()) { status = SolveStatus::kConverged; result->raw_status = "stalled"; break; }
      if (watch.ShouldStop()) { status = watch.StopStatus(); result->raw_status = "stopped"; break; }
      if (s.Exhausted()) { status = SolveStatus::kIterationLimit; result->raw_status = "max_evaluations"; break; }
      if (iter >= max_iter) { status = SolveStatus::kIterationLimit; result->raw_status = "max_iterations"; break; }
      ++iter;
      if (o.poll == PatternSearchOptions::Poll::kMadsOrthogonal) dirs = PollDirections(n, o.poll, &rng);
      // Poll centre: phase one polls the least violation; the progressive barrier polls the
      // infeasible incumbent when it is better in f than the feasible one (its primary centre).
      bool from_feasible = feasible.ok;
      if (phase_one) from_feasible = false;
      else if (progressive && feasible.ok && infeasible.ok) from_feasible = feasible.f <= infeasible.f;
      const Candidate& center = from_feasible ? feasible : infeasible;
      if (!center.ok) { status = SolveStatus::kDiverged; result->raw_status = "start_not_evaluable"; break; }
      // Takes c as an incumbent when it is better (2) or, progressive barrier, only lowers the
      // infeasible incumbent's violation (1); 0: rejected.
      auto accept = [&](const Candidate& c) -> int {
        if (!c.ok) return 0;
        if (phase_one) {
          if (c.h < infeasible.h) {
            infeasible = c;
            if (c.h == 0) { feasible = c; phase_one = false; }
            return 2;
          }
        } else if (c.h == 0) {
          if (!feasible.ok || c.f < feasible.f) { feasible = c; return 2; }
        } else if (progressive && c.h <= h_max) {
          // Dominates the infeasible incumbent, or at least lowers its violation.
          if (!infeasible.ok || (c.h <= infeasible.h && c.f <= infeasible.f && (c.h < infeasible.h || c.f < infeasible.f))) {
            infeasible = c;
            return 2;
          }
          if (c.h < infeasible.h) {
            infeasible = c;
            return 1;
          }
        }
        return 0;
      };
      // accept() rejects every c with f >= feasible.f unless it is phase one's or the
      // progressive barrier's infeasible one (0 < h <= h_max): with a feasible incumbent, out of
      // phase one and no such h possible (extreme barrier, or h_max = 0 as from a feasible
      // start), a point with f >= feasible.f is rejected whatever its c, which then need not be
      // evaluated (the constraint's eigenvalues are most of a strict evaluation).
      auto reject_from = [&]() -> const double* {
        const bool infeasible_takeable = phase_one || (progressive && h_max > 0);
        return !infeasible_takeable && feasible.ok ? &feasible.f : nullptr;
      };
      bool success = false, improving = false;
      Eigen::VectorXd moved;  // the last point taken as an incumbent
      for (int k = 0; k < 2 * n && !s.Exhausted(); ++k) {
        // The last successful direction is polled first (MATLAB's "Success" order).
        const int col = last_success >= 0 ? (k == 0 ? last_success : (k <= last_success ? k - 1 : k)) : k;
        const Eigen::VectorXd x = s.Poll(center.x, dirs.col(col), mesh);
        if (x == center.x) continue;
        const int taken = accept(s.Evaluate(x, reject_from()));
        if (taken > 0) moved = x;
        if (taken == 1) improving = true;
        if (taken == 2) {
          success = true;
          last_success = col;
          if (o.opportunistic) break;
        }
      }
      // Search step: the moved incumbent's projected variables to their minimiser.
      if (Eigen::VectorXd projected; moved.size() > 0 && !s.Exhausted() && s.Project(moved, &projected))
        accept(s.Evaluate(projected, reject_from()));
      if (progressive && infeasible.ok) h_max = std::min(h_max, infeasible.h);
      history.push_back(progress());
      if (success) {
        ++details.successful_polls;
        mesh = std::min(mesh * o.expansion, 1.0);
      } else if (!improving) {
        mesh *= o.contraction;
        last_success = -1;
      }
    }
    const Candidate& best = feasible.ok ? feasible : infeasible;
    result->status = status;
    if (!feasible.ok && status == SolveStatus::kConverged) result->status = SolveStatus::kInfeasible;
    result->x = best.ok ? best.x : x0;
    result->f = best.f;
    result->violation = best.h;
    result->evaluations = s.evaluations();
    result->iterations = iter;
    details.final_mesh = mesh;
    result->details = details;
  }
};

}  // namespace

std::unique_ptr<Backend> MakePatternSearch() { return std::make_unique<PatternSearch>(); }

}  // namespace modeshaper::optimize::internal
