// Every backend on problems whose optimum is known; statuses, cancel, Ipopt's derivative checker.
#include <dlfcn.h>

#include <coin/IpUtils.hpp>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "optimize/study.h"
#include "optimize_fixtures.h"

namespace modeshaper::optimize {
namespace {

using testing::PendulumSpec;
using testing::Read;

// A~ = [[0, 1], [a21, a22]] with target -0.5 +- 2j: the optimum a21 = -4.25, a22 = -1 is exact.
Json AffineSpec() {
  return Json::parse(R"({"model": {"type": "affine", "a0": {"rows": 2, "cols": 2, "data": [0, 1, 0, 0]},
      "free": [[2, 1], [2, 2]]}, "targets": [{"eigenvalue": [-0.5, 2], "eigenvector": [[1, 0], [-0.5, 2]]}],
      "phi": -1, "bounds": {"groups": {"entry": [-10, 10]}}})");
}

// A 3-state affine structure with one unspecified eigenvalue held below phi = -2 (the
// unconstrained optimum has it at -1): the strict constraint is active at the known optimum.
Json ConstrainedSpec() {
  return Json::parse(R"({"model": {"type": "affine",
      "a0": {"rows": 3, "cols": 3, "data": [0, 1, 0, 0, 0, 0, 0, 0, -1]},
      "free": [[2, 1], [2, 2], [3, 3]]},
      "targets": [{"eigenvalue": [-0.5, 2], "eigenvector": [[1, 0], [-0.5, 2], [0, 0]]}],
      "phi": -2, "bounds": {"groups": {"entry": [-10, 10]}}})");
}

// Ipopt's acceptable stop before 13 Dec 2026 (acceptable_tol 1e-4 held for 5 iterations; now
// 1e-2 at the first iterate): the trials some tests pin were found with it.
void PreviousAcceptableStop(IpoptOptions* o) {
  o->acceptable_tolerance = 1e-4;
  o->acceptable_iterations = 5;
}

// min 1 + 1e-3 (x - 0.3)^2 on [0, 1]: from x = 0.9 f can fall by 3.6e-4 of f at most.
class FlatBowl : public testing::BoundedNlp {
 public:
  FlatBowl() : BoundedNlp(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1)) {}
  bool Evaluate(const Eigen::VectorXd& x, bool, NlpPoint* out) const override {
    out->f = 1 + 1e-3 * (x(0) - 0.3) * (x(0) - 0.3);
    out->c.resize(0);
    return true;
  }
};

TEST(PatternSearch, StopsAsStalledWhenTheIncumbentNoLongerImproves) {
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  const FlatBowl nlp;
  SolverOptions o;
  o.polish_iterations = 0;
  o.pattern.stall_iterations = 5;
  o.pattern.stall_tolerance = 1e-2;
  SolverResult stalled, off;
  backend->Solve(nlp, Eigen::VectorXd::Constant(1, 0.9), o, JobContext(), &stalled);
  EXPECT_EQ(stalled.status, SolveStatus::kConverged);
  EXPECT_EQ(stalled.raw_status, "stalled");
  EXPECT_EQ(stalled.iterations, 5);  // the first 5 polls together lower f by < 1e-2 f
  o.pattern.stall_iterations = 0;  // MATLAB's rules only: runs down to the mesh tolerance
  backend->Solve(nlp, Eigen::VectorXd::Constant(1, 0.9), o, JobContext(), &off);
  EXPECT_EQ(off.raw_status, "mesh_tolerance");
  EXPECT_GT(off.iterations, stalled.iterations);
  EXPECT_NEAR(off.x(0), 0.3, 1e-4);
}

class KnownOptimum : public ::testing::TestWithParam<BackendKind> {};

TEST_P(KnownOptimum, ReachesTheExactDesignFromMostStarts) {
  OptimizeSpec s = Read(AffineSpec());
  auto backend = MakeBackend(GetParam());
  StudyOptions st;
  st.random_trials = 10;
  st.seed = 3;
  StudyResult r = MonteCarlo(s.problem, *backend, s.solver, st, JobContext());
  int exact = 0;
  // Pattern search stops at mesh 1e-6 of the bound width (20): J ~ 1e-5 is its resolution.
  for (const auto& t : r.trials) exact += t.figures.j_comp < 1e-4 && t.status == SolveStatus::kConverged;
  EXPECT_GE(exact, 8) << ToString(GetParam());
  const Eigen::VectorXd& best = r.trials[static_cast<std::size_t>(r.summary.best_trial)].parameters;
  EXPECT_NEAR(best(0), -4.25, 1e-4);
  EXPECT_NEAR(best(1), -1.0, 1e-4);
}

TEST_P(KnownOptimum, HoldsTheUnspecifiedEigenvalueAtPhi) {
  OptimizeSpec s = Read(ConstrainedSpec());
  auto backend = MakeBackend(GetParam());
  const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 5, 0), JobContext());
  EXPECT_EQ(t.status, SolveStatus::kConverged) << t.solve.raw_status;
  EXPECT_TRUE(t.figures.phi_met);
  EXPECT_LT(t.figures.j_comp, 1e-4);  // the a33 entry decouples: exact and feasible
  EXPECT_LE(t.parameters(2), -2.0 + 1e-6);  // every a33 <= phi is optimal
}

INSTANTIATE_TEST_SUITE_P(Backends, KnownOptimum,
                         ::testing::Values(BackendKind::kIpopt, BackendKind::kPatternSearch, BackendKind::kCobyla),
                         [](const auto& p) { return std::string(ToString(p.param)); });

// All three actuators: the target is exactly reachable. Each backend from 6 seeded starts;
// the polish (Gauss-Newton / Levenberg-Marquardt on the residual) takes a backend's answer to
// round-off when the backend got near. Measured on 10 starts: Ipopt 10, COBYLA 9; pattern
// search with its default polls (conforming MADS, model search) 5 of these 6 and 19 of 20
// starts, with MATLAB's GPS poll and no search 2 of 20 (it mostly ended far from an exact
// design, J ~ 0.3-6, which no local polish fixes).
class FullyActuated : public ::testing::TestWithParam<std::pair<BackendKind, int>> {};

TEST_P(FullyActuated, MeetsThePendulumTargetExactlyFromSeededStarts) {
  const auto [kind, at_least] = GetParam();
  OptimizeSpec s = Read(PendulumSpec("[1,2,3]", "loose"));
  auto backend = MakeBackend(kind);
  StudyOptions st;
  st.random_trials = 6;
  st.seed = 1;
  st.threads = 2;
  StudyResult r = MonteCarlo(s.problem, *backend, s.solver, st, JobContext());
  int exact = 0;
  for (const auto& t : r.trials) exact += t.figures.j_comp < 1e-8;
  EXPECT_GE(exact, at_least) << ToString(kind);
}

INSTANTIATE_TEST_SUITE_P(Backends, FullyActuated,
                         ::testing::Values(std::pair{BackendKind::kIpopt, 5}, std::pair{BackendKind::kCobyla, 4},
                                           std::pair{BackendKind::kPatternSearch, 5}),
                         [](const auto& p) { return std::string(ToString(p.param.first)); });

// Strict tight (phi active): the polish stops once a step lowers f by at most round-off; polishing
// on from where it stopped lowers J by no more than that either.
// The two "within 1 % of the best" fractions: among phi-met trials against the best phi-met J,
// and over every trial against the least J (a relaxed design can reach the least J without
// meeting phi); designs at round-off J count as at the best either way.
TEST(Optimize, SummaryCountsTrialsNearTheBestWithAndWithoutPhi) {
  auto trial = [](double j, bool met) {
    TrialResult t;
    t.figures.j_comp = j;
    t.figures.phi_met = met;
    t.solve.evaluations = 10;
    return t;
  };
  const std::vector<TrialResult> trials = {trial(1.0, true), trial(1.005, true), trial(0.5, false), trial(0.502, false),
                                           trial(2.0, true), trial(1.02, true)};
  const StudySummary s = internal::Summarize(trials, 0.01);
  EXPECT_EQ(s.trials, 6);
  EXPECT_EQ(s.best_trial, 0);  // the least J among the phi-met ones
  EXPECT_DOUBLE_EQ(s.within_best_fraction, 2.0 / 6);    // 1.0 and 1.005
  EXPECT_DOUBLE_EQ(s.within_best_j_fraction, 2.0 / 6);  // 0.5 and 0.502
  EXPECT_DOUBLE_EQ(s.phi_met_fraction, 4.0 / 6);
  EXPECT_EQ(s.j_min, 0.5);
  EXPECT_EQ(s.j_max, 2.0);
  EXPECT_EQ(s.evaluations, 60);
  // Round-off designs: 1e-15 and 3e-12 are both "the best" (1e-10 absolute slack).
  const StudySummary r = internal::Summarize({trial(1e-15, true), trial(3e-12, false), trial(0.1, true)}, 0.01);
  EXPECT_DOUBLE_EQ(r.within_best_fraction, 1.0 / 3);
  EXPECT_DOUBLE_EQ(r.within_best_j_fraction, 2.0 / 3);
  // No phi-met trial: the best trial is the least J, and no trial counts as near a phi-met best.
  const StudySummary n = internal::Summarize({trial(0.3, false), trial(0.2, false)}, 0.01);
  EXPECT_EQ(n.best_trial, 1);
  EXPECT_EQ(n.within_best_fraction, 0.0);
  EXPECT_DOUBLE_EQ(n.within_best_j_fraction, 0.5);
  EXPECT_EQ(internal::Summarize({}, 0.01).trials, 0);
}

TEST(Optimize, PolishStopsOnlyWhereFurtherStepsNoLongerLowerJ) {
  OptimizeSpec s = Read(PendulumSpec());
  const internal::DesignNlp nlp(s.problem, "/spec");
  auto backend = MakeBackend(BackendKind::kIpopt);
  for (int trial = 0; trial < 3; ++trial) {
    const TrialResult t = internal::Solve(nlp, *backend, s.solver, RandomStart(s.problem, 1, trial), JobContext());
    ASSERT_EQ(t.status, SolveStatus::kConverged) << t.solve.raw_status;
    EXPECT_GT(t.solve.polish_steps, 0);
    SolverResult more = t.solve;
    more.polish_steps = 0;
    internal::Polish(nlp, s.solver.polish_iterations, JobContext(), &more);
    EXPECT_GE(more.f, t.solve.f * (1 - 1e-11)) << trial;
    EXPECT_LE(more.violation, t.solve.violation);
  }
}

// relaxed.independence is an Nlp constraint like the strict eigenvalue one: every backend
// returns a design that keeps it (log det(X^H X) >= log eps), and Ipopt's meets phi on A~ itself.
TEST(Optimize, EveryBackendKeepsTheRelaxedIndependenceConstraint) {
  for (BackendKind k : {BackendKind::kIpopt, BackendKind::kPatternSearch, BackendKind::kCobyla}) {
    OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", "relaxed"));
    s.problem.relaxed_independence = 1e-6;
    s.solver.pattern.max_evaluations = s.solver.cobyla.max_evaluations = 20000;  // (test time)
    const internal::DesignNlp nlp(s.problem, "/spec");
    ASSERT_EQ(nlp.independence_row(), 0);
    auto backend = MakeBackend(k);
    const TrialResult t = internal::Solve(nlp, *backend, s.solver, RandomStart(s.problem, 1, 0), JobContext());
    NlpPoint p;
    ASSERT_TRUE(nlp.Evaluate(t.solve.x, false, &p)) << ToString(k);
    if (k == BackendKind::kCobyla) {
      // COBYLA's linear models end a hair outside a curved constraint (log det 5e-5 below
      // log eps at the full budget, i.e. det within 0.01 % of eps): kept to 1e-3 here.
      EXPECT_GE(p.c(0), std::log(1e-6) - 1e-3);
    } else {
      EXPECT_GE(p.c(0), std::log(1e-6) - s.problem.phi_tolerance) << ToString(k);
      EXPECT_LE(t.solve.violation, 1e-12) << ToString(k);
    }
    if (k == BackendKind::kIpopt) {
      EXPECT_EQ(t.status, SolveStatus::kConverged) << t.solve.raw_status;
      EXPECT_TRUE(t.figures.phi_met);
    }
  }
}

TEST(Optimize, PolishIsOffWithZeroIterations) {
  OptimizeSpec s = Read(PendulumSpec("[1,2,3]", "loose", "strict", "\"cobyla\""));
  s.solver.polish_iterations = 0;
  auto backend = MakeBackend(BackendKind::kCobyla);
  const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 0), JobContext());
  EXPECT_EQ(t.solve.polish_steps, 0);
}

TEST(Optimize, StrictIpoptMeetsPhiOnTheUnderActuatedPendulum) {
  OptimizeSpec s = Read(PendulumSpec());
  auto backend = MakeBackend(BackendKind::kIpopt);
  const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 0), JobContext());
  EXPECT_TRUE(t.figures.phi_met);
  EXPECT_LT(t.figures.j_comp, 2.44);  // thesis Table III / Fig. 31 median, strict gradient tight
  EXPECT_GT(t.figures.j_comp, 0.5);   // under-actuated: not exact
}

TEST(Optimize, CancelFlagStopsEveryBackend) {
  OptimizeSpec s = Read(PendulumSpec());
  std::atomic<int> cancel{1};
  JobContext ctx(JobOptions{}, {}, &cancel);
  for (BackendKind k : {BackendKind::kIpopt, BackendKind::kPatternSearch, BackendKind::kCobyla}) {
    auto backend = MakeBackend(k);
    const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 0), ctx);
    EXPECT_EQ(t.status, SolveStatus::kCancelled) << ToString(k);
    EXPECT_LT(t.solve.evaluations, 100) << ToString(k);
  }
}

TEST(Optimize, TrialTimeLimitGivesTimedOut) {
  OptimizeSpec s = Read(PendulumSpec());
  s.solver.time_limit_s = 0.01;
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 0), JobContext());
  EXPECT_EQ(t.status, SolveStatus::kTimedOut);
  EXPECT_LT(t.solve.seconds, 0.5);
}

TEST(Optimize, ExtremeBarrierRecoversFromAnInfeasibleStart) {
  OptimizeSpec s = Read(ConstrainedSpec());
  s.solver.pattern.barrier = PatternSearchOptions::Barrier::kExtreme;
  Eigen::VectorXd start = s.problem.nominal;
  start << -1, 0.5, 1.0;  // a33 = +1: unstable, far above phi
  auto backend = MakeBackend(BackendKind::kPatternSearch);
  const TrialResult t = Optimize(s.problem, *backend, s.solver, start, JobContext());
  ASSERT_TRUE(std::holds_alternative<PatternSearchDetails>(t.solve.details));
  EXPECT_TRUE(std::get<PatternSearchDetails>(t.solve.details).phase_one);
  EXPECT_TRUE(t.figures.phi_met);
}

TEST(Optimize, ReportsInfeasibleWhenNoDesignMeetsPhi) {
  // The 2 x 2 block is fixed at the exact design; a33 cannot go below -1.5, so phi = -2 is out
  // of reach whichever eigenvalues the targets are paired with.
  Json spec = ConstrainedSpec();
  spec["model"]["a0"]["data"] = Json::parse("[0, 1, 0, -4.25, -1, 0, 0, 0, 0]");
  spec["model"]["free"] = Json::parse("[[3, 3]]");
  spec["bounds"] = Json::parse(R"({"parameters": {"a_3_3": [-1.5, 0]}})");
  OptimizeSpec s = Read(spec);
  for (BackendKind k : {BackendKind::kIpopt, BackendKind::kPatternSearch}) {
    auto backend = MakeBackend(k);
    const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 0), JobContext());
    EXPECT_FALSE(t.figures.phi_met) << ToString(k);
    EXPECT_TRUE(t.status == SolveStatus::kInfeasible || t.status == SolveStatus::kPhiNotMet ||
                t.status == SolveStatus::kDiverged)
        << ToString(k) << " " << ToString(t.status);
  }
}

// A trial's status describes the design it returns; the backend's own word stays in raw_status.
TEST(Optimize, TrialStatusDescribesTheReturnedDesign) {
  SolverResult r;
  DesignFigures met;
  met.phi_met = true;
  DesignFigures unmet;
  unmet.phi_met = false;
  auto status = [&](SolveStatus backend, double f, double violation, const DesignFigures& fig) {
    r.status = backend;
    r.f = f;
    r.violation = violation;
    return internal::TrialStatus(r, fig, 1e-6);
  };
  // Stopped short, but the (polished) design is feasible with J at round-off: a global minimum.
  for (SolveStatus s : {SolveStatus::kInfeasible, SolveStatus::kIterationLimit, SolveStatus::kDiverged}) {
    EXPECT_EQ(status(s, 1e-28, 0, met), SolveStatus::kConverged) << ToString(s);
    EXPECT_EQ(status(s, 1e-28, 0, unmet), SolveStatus::kPhiNotMet) << ToString(s);  // relaxed: phi not a constraint
  }
  // Feasible design above round-off: an infeasible verdict does not describe it.
  EXPECT_EQ(status(SolveStatus::kInfeasible, 0.5, 1e-14, met), SolveStatus::kIterationLimit);
  EXPECT_EQ(status(SolveStatus::kIterationLimit, 0.5, 0, met), SolveStatus::kIterationLimit);
  // Infeasible designs stay infeasible, however small J is.
  EXPECT_EQ(status(SolveStatus::kInfeasible, 1e-28, 1e-6, met), SolveStatus::kInfeasible);
  EXPECT_EQ(status(SolveStatus::kIterationLimit, 1e-28, 1e-6, met), SolveStatus::kIterationLimit);
  // Limits the job set and the backend's own verdicts are kept.
  EXPECT_EQ(status(SolveStatus::kTimedOut, 1e-28, 0, met), SolveStatus::kTimedOut);
  EXPECT_EQ(status(SolveStatus::kCancelled, 1e-28, 0, met), SolveStatus::kCancelled);
  EXPECT_EQ(status(SolveStatus::kConverged, 0.5, 0, met), SolveStatus::kConverged);
  EXPECT_EQ(status(SolveStatus::kConverged, 0.5, 0, unmet), SolveStatus::kPhiNotMet);
}

// Trial 5 of the seed-1 strict loose study: Ipopt ends in its restoration phase with
// Infeasible_Problem_Detected, the polish takes the point to J ~ 1e-15 with phi met, so the
// trial is converged (raw status kept).
TEST(IpoptBackend, PolishedDesignAfterIpoptInfeasibleIsNotReportedInfeasible) {
  OptimizeSpec s = Read(PendulumSpec("[1,2]", "loose", "strict"));
  PreviousAcceptableStop(&s.solver.ipopt);
  auto backend = MakeBackend(BackendKind::kIpopt);
  const TrialResult t = Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 5), JobContext());
  ASSERT_EQ(t.solve.raw_status, "Infeasible_Problem_Detected");
  EXPECT_GT(t.solve.polish_steps, 0);
  EXPECT_LT(t.figures.j_comp, 1.5e-13);
  EXPECT_TRUE(t.figures.phi_met);
  EXPECT_LE(t.solve.violation, 1e-12);
  EXPECT_EQ(t.status, SolveStatus::kConverged);
  EXPECT_EQ(t.solve.status, SolveStatus::kInfeasible);  // the backend's mapped status, unchanged
}

TEST(IpoptBackend, DerivativeCheckerFindsNoErrorsOnThePendulum) {
  for (const char* formulation : {"strict", "relaxed"}) {
    OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", formulation));
    const std::string log = ::testing::TempDir() + "/ipopt_derivative_check_" + formulation + ".txt";
    s.solver.ipopt.derivative_test = true;
    s.solver.ipopt.output_file = log;
    s.solver.ipopt.max_iterations = 1;
    auto backend = MakeBackend(BackendKind::kIpopt);
    Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 2, 0), JobContext());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find("No errors detected by derivative checker"), std::string::npos) << formulation << "\n"
                                                                                             << text.str().substr(0, 3000);
  }
}

// Trial 16 of the seed-1 strict loose study creeps along the eigenvalue constraint's edge
// (backtracked steps, slightly infeasible) to max_iter without the crawl rule; with it Ipopt
// stops early as "crawling" (iteration_limit) and the polish finishes the design. (With
// Ipopt's quality-function mu oracle, the strict formulation's default before probing.)
TEST(IpoptBackend, CrawlRuleHandsACreepingSolveToThePolish) {
  OptimizeSpec s = Read(PendulumSpec("[1,2]", "loose", "strict"));
  s.solver.ipopt.mu_oracle = IpoptOptions::MuOracle::kQualityFunction;
  PreviousAcceptableStop(&s.solver.ipopt);
  auto backend = MakeBackend(BackendKind::kIpopt);
  const Eigen::VectorXd start = RandomStart(s.problem, 1, 16);
  const TrialResult crawl = Optimize(s.problem, *backend, s.solver, start, JobContext());
  EXPECT_EQ(crawl.solve.raw_status, "crawling");
  EXPECT_EQ(crawl.solve.status, SolveStatus::kIterationLimit);
  // Polished to round-off on a feasible design: the trial reports converged (TrialStatus).
  EXPECT_EQ(crawl.status, SolveStatus::kConverged);
  EXPECT_LT(crawl.solve.iterations, 100);
  EXPECT_GT(crawl.solve.polish_steps, 0);
  EXPECT_LT(crawl.figures.j_comp, 1e-8);
  EXPECT_TRUE(crawl.figures.phi_met);
  s.solver.ipopt.crawl_window = 0;
  const TrialResult on = Optimize(s.problem, *backend, s.solver, start, JobContext());
  EXPECT_NE(on.solve.raw_status, "crawling");
  EXPECT_GT(on.solve.iterations, 4 * crawl.solve.iterations);
}

// The dense KKT solver is reentrant (MUMPS was not, so Ipopt solves were serialised): a study
// on 2 threads gives every trial exactly as one thread does.
TEST(IpoptBackend, ConcurrentTrialsMatchSequentialOnes) {
  for (const char* formulation : {"strict", "relaxed"}) {
    OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", formulation));
    auto backend = MakeBackend(BackendKind::kIpopt);
    StudyOptions st;
    st.random_trials = 8;
    st.seed = 3;
    st.threads = 1;
    const StudyResult one = MonteCarlo(s.problem, *backend, s.solver, st, JobContext());
    st.threads = 2;
    const StudyResult two = MonteCarlo(s.problem, *backend, s.solver, st, JobContext());
    ASSERT_EQ(one.trials.size(), two.trials.size());
    for (std::size_t i = 0; i < one.trials.size(); ++i) {
      EXPECT_EQ(one.trials[i].figures.j_comp, two.trials[i].figures.j_comp) << formulation << " trial " << i;
      EXPECT_EQ(one.trials[i].solve.evaluations, two.trials[i].solve.evaluations) << formulation << " trial " << i;
      EXPECT_EQ(one.trials[i].solve.status, two.trials[i].solve.status) << formulation << " trial " << i;
    }
    if (std::string(formulation) == "strict") {
      EXPECT_LT(one.summary.j_max, 1.46);  // every start at the best design, 1.44993
    }
  }
}

// A thread reuses its Ipopt application between solves with the same options: a solve after
// another one on the same thread equals the same solve on a fresh thread, bit for bit.
TEST(IpoptBackend, ReusedApplicationGivesTheSameTrialAsAFreshOne) {
  for (const char* formulation : {"strict", "relaxed"}) {
    OptimizeSpec s = Read(PendulumSpec("[1,2]", "loose", formulation));
    auto backend = MakeBackend(BackendKind::kIpopt);
    const Eigen::VectorXd start = RandomStart(s.problem, 1, 5);
    TrialResult fresh;
    std::thread([&] { fresh = Optimize(s.problem, *backend, s.solver, start, JobContext()); }).join();
    Optimize(s.problem, *backend, s.solver, RandomStart(s.problem, 1, 4), JobContext());
    const TrialResult reused = Optimize(s.problem, *backend, s.solver, start, JobContext());
    EXPECT_EQ(fresh.solve.raw_status, reused.solve.raw_status) << formulation;
    EXPECT_EQ(fresh.solve.iterations, reused.solve.iterations) << formulation;
    EXPECT_EQ(fresh.solve.evaluations, reused.solve.evaluations) << formulation;
    EXPECT_EQ(fresh.figures.j_comp, reused.figures.j_comp) << formulation;
    EXPECT_TRUE(fresh.parameters == reused.parameters) << formulation;
    EXPECT_GT(fresh.solve.iterations, 0) << formulation;
  }
}

// mu_oracle auto is probing for the strict formulation and the quality function for the
// relaxed one: the same trials as asking for those, and not the same as the other oracle.
TEST(IpoptBackend, AutoMuOracleFollowsTheFormulation) {
  using MuOracle = IpoptOptions::MuOracle;
  for (const char* formulation : {"strict", "relaxed"}) {
    OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", formulation));
    // (With the earlier acceptable stop, where the two oracles' paths differ in length on this
    // start; with today's the strict solves stop after the same number of iterations.)
    PreviousAcceptableStop(&s.solver.ipopt);
    auto backend = MakeBackend(BackendKind::kIpopt);
    const Eigen::VectorXd start = RandomStart(s.problem, 1, 2);
    ASSERT_EQ(s.solver.ipopt.mu_oracle, MuOracle::kAuto);
    const TrialResult automatic = Optimize(s.problem, *backend, s.solver, start, JobContext());
    const bool strict = std::string(formulation) == "strict";
    s.solver.ipopt.mu_oracle = strict ? MuOracle::kProbing : MuOracle::kQualityFunction;
    const TrialResult same = Optimize(s.problem, *backend, s.solver, start, JobContext());
    s.solver.ipopt.mu_oracle = strict ? MuOracle::kQualityFunction : MuOracle::kProbing;
    const TrialResult other = Optimize(s.problem, *backend, s.solver, start, JobContext());
    EXPECT_EQ(automatic.solve.evaluations, same.solve.evaluations) << formulation;
    EXPECT_EQ(automatic.solve.iterations, same.solve.iterations) << formulation;
    EXPECT_EQ(automatic.figures.j_comp, same.figures.j_comp) << formulation;
    // Ipopt's own path differs (its iterations; the evaluations include the polish's, which
    // can come out equal).
    EXPECT_NE(automatic.solve.iterations, other.solve.iterations) << formulation;
  }
}

// ipopt_backend.cc replaces libipopt's getrusage-based Ipopt::CpuTime / SysTime; the
// definitions that symbol lookup finds (and so libipopt's PLT calls) must be the program's.
TEST(IpoptBackend, IpoptClockIsTheEnginesNotLibipopts) {
  for (const char* name : {"_ZN5Ipopt7CpuTimeEv", "_ZN5Ipopt7SysTimeEv"}) {
    void* found = dlsym(RTLD_DEFAULT, name);
    ASSERT_NE(found, nullptr) << name;
    Dl_info info{};
    ASSERT_NE(dladdr(found, &info), 0) << name;
    ASSERT_NE(info.dli_fname, nullptr) << name;
    EXPECT_EQ(std::string(info.dli_fname).find("libipopt"), std::string::npos) << name << " from " << info.dli_fname;
  }
  EXPECT_EQ(Ipopt::SysTime(), 0.0);
  const double a = Ipopt::CpuTime(), b = Ipopt::CpuTime();
  EXPECT_GT(a, 0.0);
  EXPECT_GE(b, a);  // monotonic
}

}  // namespace
}  // namespace modeshaper::optimize
