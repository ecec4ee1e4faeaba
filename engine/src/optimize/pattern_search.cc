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
// Polls (PatternSearchOptions::poll): GPS's +-e_i, OrthoMADS-style +- a random orthonormal
// basis redrawn every iteration, or (the default) that basis with the variables near a bound
// kept on their coordinate directions (the poll set conforms to the nearby bounds, so a poll
// point is not bent onto the box along most of its directions).
// Model search (PatternSearchOptions::search = kModel, the default; NOMAD's quadratic-model
// search, MATLAB's SearchFcn): after a poll that failed with all 2n points around one centre evaluated,
// a quadratic model of f (gradient and curvatures from the poll points, Hessian BFGS-updated
// between such polls) is minimised under the constraints' linear models from the same points,
// within 4 meshes, and that point evaluated (with one second-order correction when it is
// infeasible); from a feasible centre the last model is also tried before each poll, and the
// poll is skipped when its point is taken. Its points are taken or rejected by the same
// barrier rules as poll points; a taken one keeps the mesh, and when the model's minimiser lies
// well inside the mesh a failed iteration contracts by up to contraction^3.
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
  Eigen::VectorXd c;  // constraint values (kept for the model search only)
};

}  // namespace

Eigen::MatrixXd PollDirections(int n, PatternSearchOptions::Poll poll, std::mt19937_64* rng,
                               const std::vector<char>* near_bound) {
  Eigen::MatrixXd basis = Eigen::MatrixXd::Identity(n, n);
  if (poll == PatternSearchOptions::Poll::kMadsOrthogonal || poll == PatternSearchOptions::Poll::kMadsConforming) {
    std::normal_distribution<double> normal;
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = normal(*rng);
    if (near_bound != nullptr)
      for (int i = 0; i < n; ++i)
        if ((*near_bound)[static_cast<std::size_t>(i)]) v(i) = 0;
    if (v.squaredNorm() > 0) basis -= 2.0 * v * v.transpose() / v.squaredNorm();
  }
  Eigen::MatrixXd d(n, 2 * n);
  d << basis, -basis;
  return d;
}

namespace {

// Quadratic model of one function (f or the violation h) around a poll centre, in the polled
// variables scaled by Nlp::scale (the poll's coordinates): the gradient and the curvature along
// each poll direction +-b_j from the 3-point parabola through the centre and the two poll points
// (central differences for unclipped points), the Hessian BFGS-updated between successive fits
// (started from B diag(curvature) B^T). The search point is the model's minimiser -H^-1 g,
// shortened to a radius of a few mesh sizes (NOMAD's quadratic-model search, trust-region
// limited; Custodio & Vicente's simplex-gradient use of the poll set).
class QuadraticModel {
 public:
  // basis: n x n orthonormal poll directions b_j; t_plus/t_minus: the poll points' signed
  // lengths along b_j (NaN: not usable), v_plus/v_minus their values, v0 the centre's; u0 the
  // centre in scaled polled coordinates. False when no direction gave a curvature.
  bool Fit(const Eigen::VectorXd& u0, double v0, const Eigen::MatrixXd& basis, const Eigen::VectorXd& t_plus,
           const Eigen::VectorXd& v_plus, const Eigen::VectorXd& t_minus, const Eigen::VectorXd& v_minus) {
    const Eigen::Index n = basis.cols();
    Eigen::VectorXd gb = Eigen::VectorXd::Zero(n), qb = Eigen::VectorXd::Constant(n, std::nan(""));
    double q_max = 0;
    int usable = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double b = t_plus(j), a = -t_minus(j), fp = v_plus(j), fm = v_minus(j);
      if (!(b > 0 && a > 0 && std::isfinite(fp) && std::isfinite(fm))) continue;
      const double q = 2 * ((fp - v0) / b + (fm - v0) / a) / (a + b);
      gb(j) = (fp - v0) / b - 0.5 * q * b;
      qb(j) = q;
      q_max = std::max(q_max, q);
      ++usable;
    }
    if (usable == 0 || !(q_max > 0)) return false;
    const double floor = 1e-3 * q_max;
    for (Eigen::Index j = 0; j < n; ++j) qb(j) = std::isnan(qb(j)) ? q_max : std::max(qb(j), floor);
    const Eigen::VectorXd g = basis * gb;
    const Eigen::MatrixXd h0 = basis * qb.asDiagonal() * basis.transpose();
    if (!has_) {
      hessian_ = h0;
    } else {
      const Eigen::VectorXd step = u0 - u_;
      const Eigen::VectorXd y = g - g_;
      const double sy = step.dot(y);
      if (step.norm() > 0 && sy > 1e-10 * step.norm() * y.norm()) {
        const Eigen::VectorXd hs = hessian_ * step;
        hessian_ += y * y.transpose() / sy - hs * hs.transpose() / step.dot(hs);
      } else if (step.norm() > 0) {
        hessian_ = h0;  // no positive curvature along the step: restart from this poll's
      }
    }
    has_ = true;
    u_ = u0;
    g_ = g;
    return true;
  }

  bool fitted() const { return has_; }
  // The model's minimiser from the last fit's centre subject to the linear model rows a p <= b
  // (none: unconstrained), as a step p of Euclidean length <= radius.
  Eigen::VectorXd Step(double radius, const Eigen::MatrixXd& a, const Eigen::VectorXd& b) const { return Step(radius, a, b, g_); }
  // The same from u, with the gradient the model predicts there.
  Eigen::VectorXd StepAt(const Eigen::VectorXd& u, double radius, const Eigen::MatrixXd& a, const Eigen::VectorXd& b) const {
    return Step(radius, a, b, g_ + hessian_ * (u - u_));
  }

 private:
  // The radius: with rows, when the minimiser is longer, the model's Hessian + mu I with
  // mu = |g| / radius (Levenberg-Marquardt: unconstrained, that step is no longer than the
  // radius), so that the rows stay satisfied; a step still longer (and without rows, the
  // minimiser) is scaled down to the radius.
  Eigen::VectorXd Step(double radius, const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& g) const {
    Eigen::VectorXd p = Minimiser(hessian_, a, b, g);
    if (a.rows() > 0 && p.norm() > radius && radius > 0) {
      const Eigen::Index n = p.size();
      p = Minimiser(hessian_ + (g.norm() / radius) * Eigen::MatrixXd::Identity(n, n), a, b, g);
    }
    const double len = p.norm();
    if (len > radius) p *= radius / len;
    return p;
  }

  // min g^T p + p^T H p / 2 s.t. a p <= b: rows are made active one at a time, most violated
  // first (a primal active set without drops: a handful of rows), each time solving the
  // equality-constrained problem through the Schur complement of H's LDL^T.
  static Eigen::VectorXd Minimiser(const Eigen::MatrixXd& hessian, const Eigen::MatrixXd& a, const Eigen::VectorXd& b,
                                   const Eigen::VectorXd& g) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(hessian);
    const Eigen::VectorXd hg = ldlt.solve(g);
    if (!hg.allFinite()) return -g;
    Eigen::VectorXd p = -hg;
    std::vector<Eigen::Index> active;
    for (Eigen::Index round = 0; round < a.rows(); ++round) {
      Eigen::Index worst = -1;
      double most = 0;
      for (Eigen::Index i = 0; i < a.rows(); ++i) {
        const double r = a.row(i).dot(p) - b(i);
        if (r > most && r > 1e-12 * (1 + std::abs(b(i))) && std::find(active.begin(), active.end(), i) == active.end()) {
          most = r;
          worst = i;
        }
      }
      if (worst < 0) break;
      active.push_back(worst);
      const Eigen::Index k = static_cast<Eigen::Index>(active.size());
      Eigen::MatrixXd aw(k, p.size());
      Eigen::VectorXd bw(k);
      for (Eigen::Index r = 0; r < k; ++r) {
        aw.row(r) = a.row(active[static_cast<std::size_t>(r)]);
        bw(r) = b(active[static_cast<std::size_t>(r)]);
      }
      // H p + aw^T l = -g, aw p = bw: (aw H^-1 aw^T) l = -(bw + aw H^-1 g).
      const Eigen::MatrixXd ha = ldlt.solve(aw.transpose());
      const Eigen::VectorXd l = (aw * ha).fullPivLu().solve(-(bw + aw * hg));
      const Eigen::VectorXd q = -hg - ha * l;
      if (!q.allFinite()) break;
      p = q;
    }
    return p;
  }

  bool has_ = false;
  Eigen::VectorXd u_, g_;
  Eigen::MatrixXd hessian_;
};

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
    if (double f; reject_from != nullptr && nlp_.EvaluateObjective(x, &f) && !(f < *reject_from)) {
      c.f = f;  // rejected (not ok), its f kept for the model search
      return c;
    }
    if (!nlp_.Evaluate(c.x, false, &point_)) return c;
    c.ok = true;
    c.f = point_.f;
    c.h = Violation(nlp_, c.x, point_.c);
    if (keep_constraints_) {
      // Rows with the same bounds sorted among themselves: the same feasible set, and a
      // continuous function of x where the Nlp's order of such rows is not (the strict
      // formulation's unspecified eigenvalues come in the eigensolver's order).
      c.c = point_.c;
      for (const std::vector<Eigen::Index>& g : groups_) {
        values_.clear();
        for (Eigen::Index i : g) values_.push_back(c.c(i));
        std::sort(values_.begin(), values_.end());
        for (std::size_t k = 0; k < g.size(); ++k) c.c(g[k]) = values_[k];
      }
    }
    return c;
  }

  // The point with its projected variables at their minimiser; false when there is no
  // projection, it fails, or it changes nothing.
  bool Project(const Eigen::VectorXd& x, Eigen::VectorXd* out) const {
    if (projection_ == nullptr) return false;
    *out = x;
    return projection_->Project(out) && *out != x;
  }

  void KeepConstraints(bool keep) {
    keep_constraints_ = keep;
    groups_.clear();
    const Eigen::VectorXd &lo = nlp_.constraint_lower(), &hi = nlp_.constraint_upper();
    std::vector<char> done(static_cast<std::size_t>(lo.size()), 0);
    for (Eigen::Index i = 0; i < lo.size(); ++i) {
      if (done[static_cast<std::size_t>(i)]) continue;
      std::vector<Eigen::Index> g;
      for (Eigen::Index k = i; k < lo.size(); ++k)
        if (!done[static_cast<std::size_t>(k)] && lo(k) == lo(i) && hi(k) == hi(i)) { g.push_back(k); done[static_cast<std::size_t>(k)] = 1; }
      if (g.size() > 1) groups_.push_back(std::move(g));
    }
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
  bool keep_constraints_ = false;
  std::vector<std::vector<Eigen::Index>> groups_;  // rows with equal bounds (two or more)
  std::vector<double> values_;
  NlpPoint point_;  // reused: its vectors keep their storage between evaluations
};

void Rows(const Nlp& nlp, const Eigen::VectorXd& c0, const Eigen::MatrixXd& jac, Eigen::MatrixXd* a, Eigen::VectorXd* b);

// The constraints' linear models around a centre with values c0, as rows a p <= b in the
// polled scaled coordinates (p the step): slopes along each poll direction from the same 3-point
// parabola as QuadraticModel's. None when a direction with two poll points lacks their c.
void LinearRows(const Nlp& nlp, const Eigen::VectorXd& c0, const Eigen::MatrixXd& basis, const Eigen::VectorXd& t_plus,
                const Eigen::MatrixXd& c_plus, const Eigen::VectorXd& t_minus, const Eigen::MatrixXd& c_minus,
                Eigen::MatrixXd* a, Eigen::VectorXd* b, Eigen::MatrixXd* jac_out) {
  const Eigen::Index n = basis.cols(), m = c0.size();
  Eigen::MatrixXd slopes = Eigen::MatrixXd::Zero(m, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double tb = t_plus(j), ta = -t_minus(j);
    if (!(tb > 0 && ta > 0)) continue;
    if (!c_plus.col(j).allFinite() || !c_minus.col(j).allFinite()) {
      jac_out->resize(0, 0);
      return;
    }
    for (Eigen::Index i = 0; i < m; ++i) {
      const double q = 2 * ((c_plus(i, j) - c0(i)) / tb + (c_minus(i, j) - c0(i)) / ta) / (ta + tb);
      slopes(i, j) = (c_plus(i, j) - c0(i)) / tb - 0.5 * q * tb;
    }
  }
  const Eigen::MatrixXd jac = slopes * basis.transpose();  // m x n, d c / d p
  *jac_out = jac;
  Rows(nlp, c0, jac, a, b);
}

// The rows a p <= b of the constraints' linear models c0 + jac p within their bounds.
void Rows(const Nlp& nlp, const Eigen::VectorXd& c0, const Eigen::MatrixXd& jac, Eigen::MatrixXd* a, Eigen::VectorXd* b) {
  const Eigen::Index n = jac.cols(), m = c0.size();
  std::vector<std::pair<Eigen::VectorXd, double>> out;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (std::isfinite(nlp.constraint_upper()(i))) out.emplace_back(jac.row(i).transpose(), nlp.constraint_upper()(i) - c0(i));
    if (std::isfinite(nlp.constraint_lower()(i))) out.emplace_back(-jac.row(i).transpose(), c0(i) - nlp.constraint_lower()(i));
  }
  a->resize(static_cast<Eigen::Index>(out.size()), n);
  b->resize(static_cast<Eigen::Index>(out.size()));
  for (std::size_t r = 0; r < out.size(); ++r) {
    a->row(static_cast<Eigen::Index>(r)) = out[r].first.transpose();
    (*b)(static_cast<Eigen::Index>(r)) = out[r].second;
  }
}

// The values of the rows of Rows() at constraint values c (the row's left side a p, exactly).
Eigen::VectorXd RowValues(const Nlp& nlp, const Eigen::VectorXd& c0, const Eigen::VectorXd& c) {
  std::vector<double> out;
  for (Eigen::Index i = 0; i < c0.size(); ++i) {
    if (std::isfinite(nlp.constraint_upper()(i))) out.push_back(c(i) - c0(i));
    if (std::isfinite(nlp.constraint_lower()(i))) out.push_back(c0(i) - c(i));
  }
  return Eigen::Map<const Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size()));
}

// x's polled variables divided by their scale (the poll's coordinates).
Eigen::VectorXd Scaled(const Nlp& nlp, const std::vector<int>& polled, const Eigen::VectorXd& x) {
  Eigen::VectorXd u(static_cast<Eigen::Index>(polled.size()));
  for (std::size_t k = 0; k < polled.size(); ++k) u(static_cast<Eigen::Index>(k)) = x(polled[k]) / nlp.scale()(polled[k]);
  return u;
}

// Model search constants (measured on the ch. VI rows, docs/benchmarks.md): the search step's
// Euclidean length in the poll's scaled coordinates is at most kSearchRadius meshes; after a
// failed poll and search the mesh contracts by contraction^w, 1 <= w <= kMaxContractions, the
// largest w that keeps contraction^w * mesh above the model step's length (GPS's mesh update
// by a power of the contraction from a finite set).
constexpr double kSearchRadius = 4.0;
constexpr int kMaxContractions = 3;

class PatternSearch : public Backend {
 public:
  BackendKind kind() const override { return BackendKind::kPatternSearch; }
  Capabilities capabilities() const override { return {false, true}; }

 protected:
  void DoSolve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options, const JobContext& ctx,
               SolverResult* result) const override {
    const PatternSearchOptions& o = options.pattern;
    // Unset stops are the final ones here; internal::Solve sets the hand-over ones when a
    // polish follows.
    const double mesh_tolerance = o.MeshTolerance(false), stall_tolerance = o.StallTolerance(false);
    const int stall_iterations = o.StallIterations(false);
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
    const int m_c = nlp.constraints();
    s.KeepConstraints(o.search == PatternSearchOptions::Search::kModel && m_c > 0);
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
    std::vector<char> near_bound(static_cast<std::size_t>(n), 0);
    Eigen::MatrixXd dirs = PollDirections(n, o.poll, &rng);
    QuadraticModel f_model, h_model;
    Eigen::MatrixXd c_jac;  // the constraints' model Jacobian from the last fit
    Eigen::VectorXd t_plus, t_minus, f_plus, f_minus, h_plus, h_minus;
    Eigen::MatrixXd c_plus, c_minus;  // m x n: the poll points' constraint values (NaN: not evaluated)
    // A poll point's length along its direction's +b_j (NaN when the box moved it off the
    // direction) with its f and h, for the model search.
    auto record = [&](const Eigen::VectorXd& c0, const Eigen::VectorXd& x, int col, const Candidate& c) {
      const Eigen::VectorXd u = Scaled(nlp, polled, x) - Scaled(nlp, polled, c0);
      const int j = col % n;
      const double t = u.dot(dirs.col(j));
      if (!((u - t * dirs.col(j)).norm() <= 1e-9 * u.norm())) return;
      const double f = std::isfinite(c.f) ? c.f : std::nan("");
      const double h = c.ok && std::isfinite(c.h) ? c.h : std::nan("");
      const bool has_c = c.ok && c.c.size() == m_c;
      if (col < n) {
        t_plus(j) = t; f_plus(j) = f; h_plus(j) = h;
        if (has_c) c_plus.col(j) = c.c;
      } else {
        t_minus(j) = t; f_minus(j) = f; h_minus(j) = h;
        if (has_c) c_minus.col(j) = c.c;
      }
    };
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
      return before - now > stall_tolerance * std::abs(before);
    };
    auto stalled = [&] {
      const int k = stall_iterations;
      if (k <= 0 || static_cast<int>(history.size()) <= k) return false;
      const Progress& a = history[history.size() - 1 - static_cast<std::size_t>(k)];
      const Progress b = progress();
      return !fell(a.feasible_f, b.feasible_f) && !fell(a.infeasible_h, b.infeasible_h) && !fell(a.infeasible_f, b.infeasible_f);
    };
    history.push_back(progress());
    while (true) {
      if (mesh < mesh_tolerance) { status = SolveStatus::kConverged; result->raw_status = "mesh_tolerance"; break; }
      if (stalled()) { status = SolveStatus::kConverged; result->raw_status = "stalled"; break; }
      if (watch.ShouldStop()) { status = watch.StopStatus(); result->raw_status = "stopped"; break; }
      if (s.Exhausted()) { status = SolveStatus::kIterationLimit; result->raw_status = "max_evaluations"; break; }
      if (iter >= max_iter) { status = SolveStatus::kIterationLimit; result->raw_status = "max_iterations"; break; }
      ++iter;
      // Poll centre: phase one polls the least violation; the progressive barrier polls the
      // infeasible incumbent when it is better in f than the feasible one (its primary centre).
      bool from_feasible = feasible.ok;
      if (phase_one) from_feasible = false;
      else if (progressive && feasible.ok && infeasible.ok) from_feasible = feasible.f <= infeasible.f;
      const Candidate& center = from_feasible ? feasible : infeasible;
      if (!center.ok) { status = SolveStatus::kDiverged; result->raw_status = "start_not_evaluable"; break; }
      if (o.poll != PatternSearchOptions::Poll::kGps2N) {  // MADS: new directions every iteration
        const bool conforming = o.poll == PatternSearchOptions::Poll::kMadsConforming;
        for (int k = 0; conforming && k < n; ++k) {
          const int i = polled[static_cast<std::size_t>(k)];
          const double step = mesh * nlp.scale()(i);
          near_bound[static_cast<std::size_t>(k)] =
              center.x(i) - nlp.lower()(i) <= step || nlp.upper()(i) - center.x(i) <= step;
        }
        dirs = PollDirections(n, o.poll, &rng, conforming ? &near_bound : nullptr);
      }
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
      bool success = false, improving = false, searched = false;
      double model_step = -1;  // the model search's step (inf-norm, scaled), -1: none
      Eigen::VectorXd moved;  // the last point taken as an incumbent
      const bool model = o.search == PatternSearchOptions::Search::kModel;
      const Candidate centre = model ? center : Candidate{};
      bool complete = model;  // every poll point around the one centre evaluated, none taken
      // One model search from the centre: the model's minimiser under the constraint rows,
      // skipped when no longer than min_length (inf-norm, scaled). When the point is rejected
      // as infeasible, one second-order correction: the rows shifted by twice what the linear
      // models missed at that point, and the corrected minimiser tried. Returns the first step's
      // length (-1: none tried).
      auto model_search = [&](const QuadraticModel& m, const Eigen::MatrixXd& rows, const Eigen::VectorXd& bounds, double min_length) {
        const Eigen::VectorXd u0 = Scaled(nlp, polled, centre.x);
        Eigen::VectorXd b = bounds;
        double first = -1;
        for (int attempt = 0; attempt < 2 && !s.Exhausted(); ++attempt) {
          const Eigen::VectorXd step = m.StepAt(u0, kSearchRadius * mesh, rows, b);
          if (attempt == 0) first = step.lpNorm<Eigen::Infinity>();
          const Eigen::VectorXd x = s.Poll(centre.x, step, 1.0);
          if (!(step.lpNorm<Eigen::Infinity>() > min_length) || x == centre.x) break;
          ++details.model_searches;
          const Candidate c = s.Evaluate(x, reject_from());
          const int taken = accept(c);
          if (taken > 0) { moved = x; complete = false; }
          if (taken == 1) improving = true;
          if (taken == 2) { searched = true; ++details.model_successes; }
          if (taken > 0 || !(c.ok && c.h > 0 && rows.rows() > 0 && c.c.size() == m_c)) break;
          const Eigen::VectorXd missed = RowValues(nlp, centre.c, c.c) - rows * (Scaled(nlp, polled, x) - u0);
          b -= 2 * missed.cwiseMax(0.0);
        }
        return first;
      };
      // Search before the poll, from a feasible centre: the last model's minimiser from here
      // (its gradient moved by its Hessian, the constraints' last Jacobian at this centre's c),
      // when longer than a tenth of the mesh. Taken as better, the poll is skipped.
      if (model && from_feasible && f_model.fitted()) {
        Eigen::MatrixXd rows(0, n);
        Eigen::VectorXd bounds(0);
        if (m_c > 0 && centre.c.size() == m_c && c_jac.rows() == m_c) Rows(nlp, centre.c, c_jac, &rows, &bounds);
        model_search(f_model, rows, bounds, 0.1 * mesh);
      }
      if (model) {  // the model search's data: the poll points' lengths along +-b_j, f, h and c
        t_plus.setConstant(n, std::nan("")); t_minus = t_plus;
        f_plus = t_plus; f_minus = t_plus; h_plus = t_plus; h_minus = t_plus;
        c_plus.setConstant(m_c, n, std::nan("")); c_minus = c_plus;
      }
      for (int k = 0; k < 2 * n && !s.Exhausted() && !searched; ++k) {
        // The last successful direction is polled first (MATLAB's "Success" order).
        const int col = last_success >= 0 ? (k == 0 ? last_success : (k <= last_success ? k - 1 : k)) : k;
        const Eigen::VectorXd x = s.Poll(center.x, dirs.col(col), mesh);
        if (x == center.x) continue;
        // The model search's constraint models need every poll point's c: no f-first rejection.
        const Candidate c = s.Evaluate(x, model && m_c > 0 ? nullptr : reject_from());
        if (model) record(centre.x, x, col, c);
        const int taken = accept(c);
        if (taken > 0) { moved = x; complete = false; }
        if (taken == 1) improving = true;
        if (taken == 2) {
          success = true;
          last_success = col;
          if (o.opportunistic) break;
        }
      }
      if (complete && s.Exhausted()) complete = false;
      if (complete) {
        // Model search: the quadratic model of f subject to the constraints' linear models
        // (from the poll points' c, when every usable direction has them); without f's model
        // and from an infeasible centre, the model of h.
        const Eigen::VectorXd u0 = Scaled(nlp, polled, centre.x);
        const Eigen::MatrixXd basis = dirs.leftCols(n);
        Eigen::MatrixXd rows(0, n);
        Eigen::VectorXd bounds(0);
        QuadraticModel* m = nullptr;
        if (f_model.Fit(u0, centre.f, basis, t_plus, f_plus, t_minus, f_minus)) {
          m = &f_model;
          if (m_c > 0 && centre.c.size() == m_c) LinearRows(nlp, centre.c, basis, t_plus, c_plus, t_minus, c_minus, &rows, &bounds, &c_jac);
        } else if (!from_feasible && h_model.Fit(u0, centre.h, basis, t_plus, h_plus, t_minus, h_minus)) {
          m = &h_model;
        }
        if (m != nullptr) model_step = model_search(*m, rows, bounds, 0.0);
      }
      // Search step: the moved incumbent's projected variables to their minimiser.
      if (Eigen::VectorXd projected; moved.size() > 0 && !s.Exhausted() && s.Project(moved, &projected))
        accept(s.Evaluate(projected, reject_from()));
      if (progressive && infeasible.ok) h_max = std::min(h_max, infeasible.h);
      history.push_back(progress());
      if (success) {
        ++details.successful_polls;
        mesh = std::min(mesh * o.expansion, 1.0);
      } else if (!improving && !searched) {
        // Model search: its minimiser within a fraction of the mesh, contract by up to
        // kMaxContractions factors at once.
        int w = 1;
        if (model_step >= 0)
          while (w < kMaxContractions && model_step < std::pow(o.contraction, w + 1) * mesh) ++w;
        mesh *= std::pow(o.contraction, w);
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
