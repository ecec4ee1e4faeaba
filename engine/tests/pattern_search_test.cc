// Pattern search's variable projection (the relaxed formulation's free eigenvectors set to
// their minimiser by a search step instead of being polled).
#include <cmath>
#include <limits>
#include <random>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "optimize/backends.h"
#include "optimize/study.h"
#include "optimize/variable_projection.h"
#include "optimize_fixtures.h"

namespace modeshaper::optimize {
namespace {

using testing::PendulumSpec;
using testing::Read;

// 3-state affine structure, one unspecified eigenvalue: A~ = [[0, 1, 0], [a21, a22, 0], [0, 0,
// a33]], target -0.5 +- 2j (exact at a21 = -4.25, a22 = -1). Relaxed: the free state is
// (lambda, v) with lambda in [-10, phi = -2]; J = 0 at a33 = lambda, v = e3.
Json RelaxedAffineSpec() {
  return Json::parse(R"({"model": {"type": "affine",
      "a0": {"rows": 3, "cols": 3, "data": [0, 1, 0, 0, 0, 0, 0, 0, -1]},
      "free": [[2, 1], [2, 2], [3, 3]]},
      "targets": [{"eigenvalue": [-0.5, 2], "eigenvector": [[1, 0], [-0.5, 2], [0, 0]]}],
      "phi": -2, "formulation": "relaxed", "bounds": {"groups": {"entry": [-10, 10]}}})");
}

TEST(VariableProjection, SetsTheRelaxedFreeEigenvectorsToTheirMinimiser) {
  const OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", "relaxed", R"("pattern_search")"));
  const internal::DesignNlp nlp(s.problem, "/spec");
  const auto projection = internal::MakeVariableProjection(nlp);
  ASSERT_NE(projection, nullptr);
  const int n = s.problem.model->states();
  const int k = nlp.unspecified();
  ASSERT_EQ(static_cast<int>(projection->projected().size()), k * n);
  const int first = projection->projected().front();
  EXPECT_EQ(projection->projected().back(), nlp.variables() - 1);

  Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 1, 0));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = first; i < nlp.variables(); ++i) x(i) = u(rng);  // arbitrary free eigenvectors
  NlpPoint before, after, grad;
  ASSERT_TRUE(nlp.Evaluate(x, false, &before));
  Eigen::VectorXd p = x;
  ASSERT_TRUE(projection->Project(&p));
  EXPECT_EQ(p.head(first), x.head(first));  // design and free eigenvalues untouched
  ASSERT_TRUE(nlp.Evaluate(p, true, &grad));
  after = grad;
  EXPECT_LT(after.f, before.f);
  for (int j = 0; j < k; ++j) {
    const Eigen::VectorXd v = p.segment(first + j * n, n);
    EXPECT_NEAR(v.cwiseAbs().maxCoeff(), 1.0, 1e-12);  // inside the [-1, 1] box, at its edge
  }
  // Stationary in the projected variables (the gradient's scale: the design part's).
  const double scale = grad.grad.head(first).norm() + 1;
  EXPECT_LT(grad.grad.tail(k * n).norm(), 1e-6 * scale) << grad.grad.tail(k * n).transpose();
  // A minimum, not only stationary: any perturbation of one free eigenvector raises f.
  for (int t = 0; t < 20; ++t) {
    Eigen::VectorXd q = p;
    const int j = t % k;
    for (int i = 0; i < n; ++i) q(first + j * n + i) += 1e-3 * u(rng);
    NlpPoint pq;
    ASSERT_TRUE(nlp.Evaluate(q, false, &pq));
    EXPECT_GE(pq.f, after.f);
  }
}

TEST(VariableProjection, IsOfferedForTheRelaxedFrobeniusFormulationOnly) {
  const OptimizeSpec strict = Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")"));
  EXPECT_EQ(internal::MakeVariableProjection(internal::DesignNlp(strict.problem, "/spec")), nullptr);
  Json two = PendulumSpec("[1,2]", "tight", "relaxed", R"("pattern_search")");
  two["norm"] = "two";
  const OptimizeSpec relaxed_two = Read(two);
  EXPECT_EQ(internal::MakeVariableProjection(internal::DesignNlp(relaxed_two.problem, "/spec")), nullptr);
}

TEST(PatternSearch, ProjectsTheRelaxedFreeEigenvectorsInsteadOfPollingThem) {
  OptimizeSpec s = Read(RelaxedAffineSpec());
  s.solver.polish_iterations = 0;  // the backend's own answer
  // GPS without the model search, the configuration the counts below were measured with. With
  // the default polls (conforming MADS, model search) 30 starts reach the optimum 13 times with
  // the projection and 26 times without it (GPS: 13 and 12), in 4 844 against 13 324
  // evaluations: see docs/kinds/optimize.md.
  s.solver.pattern.poll = PatternSearchOptions::Poll::kGps2N;
  s.solver.pattern.search = PatternSearchOptions::Search::kNone;
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  SolverOptions off = s.solver;
  off.pattern.variable_projection = false;
  int exact_on = 0, exact_off = 0;
  long evaluations_on = 0, evaluations_off = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::VectorXd start = RandomStart(s.problem, 11, trial);
    const TrialResult on = Optimize(s.problem, *backend, s.solver, start, JobContext());
    const TrialResult no = Optimize(s.problem, *backend, off, start, JobContext());
    exact_on += on.figures.j_comp < 1e-4 && on.status == SolveStatus::kConverged;
    exact_off += no.figures.j_comp < 1e-4 && no.status == SolveStatus::kConverged;
    evaluations_on += on.solve.evaluations;
    evaluations_off += no.solve.evaluations;
    // The known optimum: a21 = -4.25, a22 = -1 and the free state on a33's eigenvector.
    if (on.status == SolveStatus::kConverged) {
      EXPECT_NEAR(on.parameters(0), -4.25, 1e-3);
      EXPECT_NEAR(on.parameters(1), -1.0, 1e-3);
      EXPECT_NEAR(on.solve.f, 0.0, 1e-8);
      const Eigen::VectorXd v = on.solve.x.tail(3);
      EXPECT_NEAR(std::abs(v(2)), 1.0, 1e-6);
    }
  }
  // Measured: 4 of the 6 starts either way (the other two end at a local minimum, J_comp 0.19,
  // with and without the projection), in 2521 instead of 5849 evaluations.
  EXPECT_GE(exact_on, 4);
  EXPECT_GE(exact_on, exact_off);
  EXPECT_LT(evaluations_on, evaluations_off);  // 3 of the 7 variables are no longer polled
}

TEST(PatternSearch, ReadsTheVariableProjectionSwitch) {
  EXPECT_TRUE(Read(PendulumSpec("[1,2]", "tight", "relaxed", R"("pattern_search")")).solver.pattern.variable_projection);
  EXPECT_FALSE(Read(PendulumSpec("[1,2]", "tight", "relaxed", R"({"name": "pattern_search", "variable_projection": false})"))
                   .solver.pattern.variable_projection);
  try {
    Read(PendulumSpec("[1,2]", "tight", "relaxed", R"({"name": "pattern_search", "variable_projection": 1})"));
    ADD_FAILURE() << "a number was accepted";
  } catch (const JobError& e) {
    EXPECT_EQ(e.error().path, "/spec/backend/variable_projection");
  }
}

// An Nlp that forwards its shape to another; the test wrappers below override the evaluations.
class ForwardingNlp : public Nlp {
 public:
  explicit ForwardingNlp(const Nlp& inner) : inner_(inner) {}
  int variables() const override { return inner_.variables(); }
  int constraints() const override { return inner_.constraints(); }
  const Eigen::VectorXd& lower() const override { return inner_.lower(); }
  const Eigen::VectorXd& upper() const override { return inner_.upper(); }
  const Eigen::VectorXd& constraint_lower() const override { return inner_.constraint_lower(); }
  const Eigen::VectorXd& constraint_upper() const override { return inner_.constraint_upper(); }
  const Eigen::VectorXd& scale() const override { return inner_.scale(); }
  bool smooth() const override { return inner_.smooth(); }
  bool gauss_newton() const override { return inner_.gauss_newton(); }

 protected:
  const Nlp& inner_;
};

// Forwards to a DesignNlp, counting the calls; with objective_alone false its EvaluateObjective
// reports "cannot evaluate f alone", so pattern search evaluates every point in full (the
// search without its objective-first rejection).
class CountingNlp : public ForwardingNlp {
 public:
  CountingNlp(const Nlp& inner, bool objective_alone) : ForwardingNlp(inner), objective_alone_(objective_alone) {}
  bool Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const override {
    ++full;
    return inner_.Evaluate(x, derivatives, out);
  }
  bool EvaluateObjective(const Eigen::VectorXd& x, double* f) const override {
    if (!objective_alone_) return false;
    ++objective;
    return inner_.EvaluateObjective(x, f);
  }
  mutable int full = 0, objective = 0;

 private:
  bool objective_alone_;
};

// A study start moved by a random step of a tenth of each variable's scale, inside the bounds.
Eigen::VectorXd PointNear(const internal::DesignNlp& nlp, const OptimizeProblem& problem, int k, std::mt19937_64* rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd x = nlp.FromParameters(RandomStart(problem, 3, k));
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += 0.1 * normal(*rng) * nlp.scale()(i);
  return x.cwiseMax(nlp.lower()).cwiseMin(nlp.upper());
}

// Pattern search rejects a point on f alone (Nlp::EvaluateObjective) only where the full
// evaluation's f decides, so the two f must be the same double.
TEST(PatternSearch, ObjectiveAloneIsTheFullEvaluationsObjectiveBitForBit) {
  for (const char* formulation : {"strict", "relaxed"})
    for (const char* preset : {"tight", "loose"}) {
      const OptimizeSpec s = Read(PendulumSpec("[1,2]", preset, formulation, R"("pattern_search")"));
      const internal::DesignNlp nlp(s.problem, "/spec");
      std::mt19937_64 rng(7);
      int evaluated = 0;
      for (int k = 0; k < 200; ++k) {
        const Eigen::VectorXd x = PointNear(nlp, s.problem, k, &rng);
        NlpPoint fresh;
        const bool fresh_ok = nlp.Evaluate(x, false, &fresh);
        double f = std::nan("");
        const bool ok = nlp.EvaluateObjective(x, &f);
        NlpPoint after;  // the relaxed formulation's Evaluate takes EvaluateObjective's point
        const bool after_ok = nlp.Evaluate(x, false, &after);
        ASSERT_EQ(ok, fresh_ok) << formulation << " " << preset << " point " << k;
        ASSERT_EQ(after_ok, fresh_ok);
        if (!ok) continue;
        ++evaluated;
        EXPECT_EQ(f, fresh.f) << formulation << " " << preset << " point " << k;
        EXPECT_EQ(after.f, fresh.f);
        EXPECT_EQ(after.c, fresh.c);
      }
      EXPECT_GT(evaluated, 150) << formulation << " " << preset;
    }
}

// The objective-first rejection changes nothing but the work: the same trajectory (x, f, h,
// evaluations, iterations, status) as with every point evaluated in full, and fewer full
// evaluations where it applies (a feasible start under the progressive barrier; the extreme
// barrier once phase one found a feasible point).
TEST(PatternSearch, RejectingOnTheObjectiveFirstKeepsTheTrajectory) {
  const OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")"));
  const internal::DesignNlp nlp(s.problem, "/spec");
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  int feasible_starts = 0, infeasible_starts = 0;
  for (int k = 0; k < 400 && (feasible_starts < 2 || infeasible_starts < 2); ++k) {
    const Eigen::VectorXd x0 = nlp.FromParameters(RandomStart(s.problem, 1, k));
    NlpPoint p;
    ASSERT_TRUE(nlp.Evaluate(x0, false, &p));
    const bool feasible = Violation(nlp, x0, p.c) == 0;
    if (feasible ? feasible_starts >= 2 : infeasible_starts >= 2) continue;
    (feasible ? feasible_starts : infeasible_starts) += 1;
    for (const auto barrier : {PatternSearchOptions::Barrier::kProgressive, PatternSearchOptions::Barrier::kExtreme}) {
      SolverOptions o = s.solver;
      o.pattern.barrier = barrier;
      // No model search: it evaluates every poll point in full (its constraint models need their
      // c), so only its own points could be rejected on f.
      o.pattern.search = PatternSearchOptions::Search::kNone;
      const CountingNlp with(nlp, true), without(nlp, false);
      SolverResult a, b;
      backend->Solve(with, x0, o, JobContext(), &a);
      backend->Solve(without, x0, o, JobContext(), &b);
      const bool extreme = barrier == PatternSearchOptions::Barrier::kExtreme;
      SCOPED_TRACE(::testing::Message() << "start " << k << (feasible ? " feasible" : " infeasible") << (extreme ? " extreme" : " progressive"));
      EXPECT_EQ(a.x, b.x);
      EXPECT_EQ(a.f, b.f);
      EXPECT_EQ(a.violation, b.violation);
      EXPECT_EQ(a.evaluations, b.evaluations);
      EXPECT_EQ(a.iterations, b.iterations);
      EXPECT_EQ(a.status, b.status);
      EXPECT_EQ(a.raw_status, b.raw_status);
      EXPECT_EQ(without.full, b.evaluations);  // without: every point in full
      EXPECT_EQ(without.objective, 0);
      EXPECT_LE(with.full, a.evaluations);
      if (feasible || (extreme && a.violation == 0)) {
        // Most polls around a feasible incumbent do not lower f: most points need no c.
        EXPECT_LT(with.full, a.evaluations / 2);
      } else if (!extreme) {
        // Progressive barrier from an infeasible start: an infeasible point that lowers h is
        // taken whatever its f, so no point is rejected on f alone.
        EXPECT_EQ(with.full, a.evaluations);
        EXPECT_EQ(with.objective, 0);
      }
    }
  }
  EXPECT_EQ(feasible_starts, 2);
  EXPECT_EQ(infeasible_starts, 2);
}

// min |x - 2*1|^2 / 2 over [-2, 2]^n s.t. |x|^2 <= 1 and x_1^2 <= 1 (two rows with the same
// bounds; the second is inactive at the optimum x* = 1/sqrt(n) * 1, f* = n (2 - 1/sqrt(n))^2 / 2).
// Its constraint is curved, so a step to the boundary of its linear model ends outside it: the
// model search proposes infeasible points. Every full evaluation is recorded with its h.
class BallNlp : public testing::BoundedNlp {
 public:
  explicit BallNlp(int n)
      : BoundedNlp(Eigen::VectorXd::Constant(n, -2), Eigen::VectorXd::Constant(n, 2),
                   Eigen::VectorXd::Constant(2, -std::numeric_limits<double>::infinity()), Eigen::VectorXd::Constant(2, 1.0)) {}
  bool Evaluate(const Eigen::VectorXd& x, bool, NlpPoint* out) const override {
    out->f = 0.5 * (x.array() - 2.0).matrix().squaredNorm();
    out->c.resize(2);
    out->c << x.squaredNorm(), x(0) * x(0);
    return true;
  }
  double optimum() const {
    const double n = variables();
    return 0.5 * n * (2 - 1 / std::sqrt(n)) * (2 - 1 / std::sqrt(n));
  }
};

// Forwards to an Nlp and records every point evaluated in full with its f and violation h.
class RecordingNlp : public ForwardingNlp {
 public:
  explicit RecordingNlp(const Nlp& inner) : ForwardingNlp(inner) {}
  bool Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const override {
    if (!inner_.Evaluate(x, derivatives, out)) return false;
    points.push_back({x, out->f, Violation(inner_, x, out->c)});
    return true;
  }
  bool EvaluateObjective(const Eigen::VectorXd& x, double* f) const override { return inner_.EvaluateObjective(x, f); }
  struct Point {
    Eigen::VectorXd x;
    double f, h;
  };
  mutable std::vector<Point> points;
};

SolverOptions WithSearch(PatternSearchOptions::Search search, PatternSearchOptions::Barrier barrier) {
  SolverOptions o;
  o.pattern.search = search;
  o.pattern.barrier = barrier;
  return o;
}

// min (x - x*)^T Q (x - x*) / 2 over [-3, 3]^n, Q = R diag(1 .. 100) R^T for a random rotation R:
// an ill-conditioned valley the coordinate poll zigzags along. No constraints.
class ValleyNlp : public testing::BoundedNlp {
 public:
  explicit ValleyNlp(int n) : BoundedNlp(Eigen::VectorXd::Constant(n, -3), Eigen::VectorXd::Constant(n, 3)) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> normal;
    Eigen::MatrixXd m(n, n);
    for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = normal(rng);
    const Eigen::MatrixXd r = Eigen::HouseholderQR<Eigen::MatrixXd>(m).householderQ();
    Eigen::VectorXd d(n);
    for (int i = 0; i < n; ++i) d(i) = std::pow(100.0, i / (n - 1.0));
    q_ = r * d.asDiagonal() * r.transpose();
    x_star_ = Eigen::VectorXd::LinSpaced(n, -1, 1.5);
  }
  bool Evaluate(const Eigen::VectorXd& x, bool, NlpPoint* out) const override {
    out->f = 0.5 * (x - x_star_).dot(q_ * (x - x_star_));
    out->c.resize(0);
    return true;
  }
  const Eigen::VectorXd& x_star() const { return x_star_; }

 private:
  Eigen::VectorXd x_star_;
  Eigen::MatrixXd q_;
};

TEST(PatternSearch, ModelSearchSolvesAnIllConditionedValleyInFewerEvaluations) {
  const ValleyNlp valley(6);
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  for (const double start : {-2.5, 0.0, 2.5}) {
    SCOPED_TRACE(::testing::Message() << "start " << start);
    const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(6, start);
    SolverResult none, model;
    SolverOptions o = WithSearch(PatternSearchOptions::Search::kNone, PatternSearchOptions::Barrier::kProgressive);
    o.pattern.stall_iterations = 0;  // budgets and the mesh only
    backend->Solve(valley, x0, o, JobContext(), &none);
    o.pattern.search = PatternSearchOptions::Search::kModel;
    backend->Solve(valley, x0, o, JobContext(), &model);
    ASSERT_EQ(model.status, SolveStatus::kConverged) << model.raw_status;
    EXPECT_EQ(model.raw_status, "mesh_tolerance");
    EXPECT_LT(model.f, 1e-10);
    EXPECT_LT((model.x - valley.x_star()).lpNorm<Eigen::Infinity>(), 1e-4) << model.x.transpose();
    EXPECT_LE(model.f, std::max(none.f, 1e-12));
    EXPECT_LT(2 * model.evaluations, none.evaluations) << model.evaluations << " vs " << none.evaluations;
    EXPECT_GT(std::get<PatternSearchDetails>(model.details).model_successes, 0);
  }
}

// On the ball the coordinate poll stalls where the curved constraint blocks every axis (e.g. at
// e_1, f = 8.5 against f* = 6.03); the search's steps along the constraints' linear models, with
// the second-order correction, reach x*.
TEST(PatternSearch, ModelSearchSolvesAKnownOptimumOnACurvedConstraint) {
  const BallNlp ball(5);
  const double x_star = 1 / std::sqrt(5.0);
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  for (const auto barrier : {PatternSearchOptions::Barrier::kProgressive, PatternSearchOptions::Barrier::kExtreme})
    for (const double start : {0.0, 1.5}) {  // feasible, and infeasible (|x|^2 = 11.25)
      SCOPED_TRACE(::testing::Message() << "start " << start << (barrier == PatternSearchOptions::Barrier::kExtreme ? " extreme" : " progressive"));
      const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(5, start);
      SolverResult none, model;
      backend->Solve(ball, x0, WithSearch(PatternSearchOptions::Search::kNone, barrier), JobContext(), &none);
      backend->Solve(ball, x0, WithSearch(PatternSearchOptions::Search::kModel, barrier), JobContext(), &model);
      ASSERT_EQ(model.status, SolveStatus::kConverged) << model.raw_status;
      EXPECT_EQ(model.violation, 0);
      EXPECT_NEAR(model.f, ball.optimum(), 1e-4 * ball.optimum());
      EXPECT_LT((model.x.array() - x_star).abs().maxCoeff(), 5e-3) << model.x.transpose();
      EXPECT_GT(std::get<PatternSearchDetails>(model.details).model_successes, 0);
      EXPECT_LT(model.f, none.f);
    }
}

// The search step's points go through the poll's acceptance rules: whatever it proposes, the
// feasible incumbent returned is the least f among the feasible points evaluated (an infeasible
// point is never taken as the feasible incumbent), the extreme barrier from a feasible start
// never leaves feasibility, and without a feasible point the progressive barrier's answer has
// no more violation than the start. Checked on the ball problem and on strict ch. VI pendulum
// starts (a discontinuous eigenvalue constraint), where the search proposes infeasible points.
TEST(PatternSearch, ModelSearchNeverTakesAPointTheBarrierRejects) {
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  const OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")"));
  const internal::DesignNlp design(s.problem, "/spec");
  const BallNlp ball(5);
  struct Case {
    const Nlp* nlp;
    Eigen::VectorXd x0;
  };
  std::vector<Case> cases = {{&ball, Eigen::VectorXd::Constant(5, 0.0)}, {&ball, Eigen::VectorXd::Constant(5, 1.5)}};
  for (int k = 0; k < 4; ++k) cases.push_back({&design, design.FromParameters(RandomStart(s.problem, 1, k))});
  int infeasible_seen = 0, searches = 0;
  for (std::size_t i = 0; i < cases.size(); ++i)
    for (const auto barrier : {PatternSearchOptions::Barrier::kProgressive, PatternSearchOptions::Barrier::kExtreme}) {
      const bool extreme = barrier == PatternSearchOptions::Barrier::kExtreme;
      SCOPED_TRACE(::testing::Message() << "case " << i << (extreme ? " extreme" : " progressive"));
      const RecordingNlp rec(*cases[i].nlp);
      SolverOptions o = s.solver;
      o.pattern = WithSearch(PatternSearchOptions::Search::kModel, barrier).pattern;
      o.pattern.max_evaluations = 3000;
      SolverResult r;
      backend->Solve(rec, cases[i].x0, o, JobContext(), &r);
      ASSERT_FALSE(rec.points.empty());
      searches += std::get<PatternSearchDetails>(r.details).model_searches;
      const double h_start = rec.points.front().h;
      double best_feasible = std::numeric_limits<double>::infinity();
      bool returned_was_evaluated = false;
      for (const auto& p : rec.points) {
        if (p.h == 0) best_feasible = std::min(best_feasible, p.f);
        else ++infeasible_seen;
        returned_was_evaluated |= p.x == r.x && p.f == r.f && p.h == r.violation;
      }
      EXPECT_TRUE(returned_was_evaluated);
      if (std::isfinite(best_feasible)) {
        EXPECT_EQ(r.violation, 0);
        EXPECT_EQ(r.f, best_feasible);
      } else if (!extreme) {
        EXPECT_LE(r.violation, h_start);
      }
      if (extreme && h_start == 0) {
        for (const auto& p : rec.points) EXPECT_TRUE(p.h > 0 || p.f >= r.f);  // monotone, feasible
      }
    }
  EXPECT_GT(searches, 0);
  EXPECT_GT(infeasible_seen, 0);  // the rules had something to reject
}

// Each bad value of the pattern-search backend option `key` is a typed error at its path.
void ExpectRejected(const std::string& key, std::initializer_list<const char*> bad_values) {
  for (const char* bad : bad_values) {
    try {
      Read(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", ")" + key + "\": " + bad + "}"));
      ADD_FAILURE() << key << " = " << bad << " was accepted";
    } catch (const JobError& e) {
      EXPECT_EQ(e.error().path, "/spec/backend/" + key) << bad;
    }
  }
}

TEST(PatternSearch, ReadsTheSearchOption) {
  EXPECT_EQ(Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")")).solver.pattern.search,
            PatternSearchOptions::Search::kModel);  // the default
  EXPECT_EQ(Read(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "search": "model"})")).solver.pattern.search,
            PatternSearchOptions::Search::kModel);
  EXPECT_EQ(Read(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "search": "none"})")).solver.pattern.search,
            PatternSearchOptions::Search::kNone);
  ExpectRejected("search", {R"("quadratic")", R"(1)", R"(true)", R"("")", R"("Model")"});
}

TEST(PatternSearch, ReadsThePollOption) {
  using Poll = PatternSearchOptions::Poll;
  EXPECT_EQ(Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")")).solver.pattern.poll, Poll::kMadsConforming);
  for (const auto& [name, poll] : {std::pair{"gps_2n", Poll::kGps2N}, std::pair{"mads_orthogonal", Poll::kMadsOrthogonal},
                                   std::pair{"mads_conforming", Poll::kMadsConforming}}) {
    EXPECT_EQ(Read(PendulumSpec("[1,2]", "tight", "strict", std::string(R"({"name": "pattern_search", "poll": ")") + name + "\"}"))
                  .solver.pattern.poll,
              poll)
        << name;
  }
  ExpectRejected("poll", {R"("mads")", R"(2)", R"("GPS_2N")"});
}

// [B, -B] with B orthonormal for every poll; GPS's B is the identity; the conforming MADS basis
// keeps e_i for the variables near a bound and has no such column otherwise, and the same
// generator state with no variable near a bound gives OrthoMADS' basis.
TEST(PatternSearch, PollDirectionsSpanPositivelyAndConformToNearbyBounds) {
  using Poll = PatternSearchOptions::Poll;
  const int n = 7;
  auto expect_positive_basis = [&](const Eigen::MatrixXd& d) {
    ASSERT_EQ(d.rows(), n);
    ASSERT_EQ(d.cols(), 2 * n);
    const Eigen::MatrixXd b = d.leftCols(n);
    EXPECT_LT((b.transpose() * b - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(d.rightCols(n), -b);
  };
  std::mt19937_64 rng(5);
  const Eigen::MatrixXd gps = internal::PollDirections(n, Poll::kGps2N, &rng);
  expect_positive_basis(gps);
  EXPECT_EQ(gps.leftCols(n), Eigen::MatrixXd::Identity(n, n));

  const std::vector<char> near = {1, 0, 0, 1, 0, 0, 0};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 a(seed), b(seed), c(seed);
    const Eigen::MatrixXd conforming = internal::PollDirections(n, Poll::kMadsConforming, &a, &near);
    expect_positive_basis(conforming);
    for (int i = 0; i < n; ++i) {
      const Eigen::VectorXd col = conforming.col(i);
      if (near[static_cast<std::size_t>(i)]) {
        EXPECT_EQ(col, Eigen::VectorXd::Unit(n, i)) << "seed " << seed << " column " << i;
      } else {
        EXPECT_EQ(col(0), 0.0);  // orthogonal to the kept coordinates
        EXPECT_EQ(col(3), 0.0);
        EXPECT_LT(col.cwiseAbs().maxCoeff(), 1.0 - 1e-9) << "a free column is not a coordinate direction";
      }
    }
    const std::vector<char> none(static_cast<std::size_t>(n), 0);
    EXPECT_EQ(internal::PollDirections(n, Poll::kMadsConforming, &b, &none), internal::PollDirections(n, Poll::kMadsOrthogonal, &c));
  }
  // Every variable near a bound: the coordinate basis.
  const std::vector<char> all(static_cast<std::size_t>(n), 1);
  EXPECT_EQ(internal::PollDirections(n, Poll::kMadsConforming, &rng, &all).leftCols(n), Eigen::MatrixXd::Identity(n, n));
}

}  // namespace
}  // namespace modeshaper::optimize
