#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "modeshaper/models/plant_model.h"
#include "modeshaper/optimize/spec.h"
#include "modeshaper/pareto/pareto.h"
#include "test_util.h"

namespace modeshaper {
namespace {

// The chapter VI pendulum target, strict formulation, pattern search (fast), tight bounds.
Json PendulumOptimize() {
  return Json::parse(R"({
    "model": {"type": "pendulum_chain", "links": 3, "actuated": [1, 2]},
    "targets": [{"eigenvalue": [-0.1, 1.5707963267948966],
                 "positions": [[1, 0], [0.7071067811865476, 0.7071067811865476], [0, 1]]}],
    "phi": -0.4, "formulation": "strict",
    "backend": {"name": "pattern_search"}, "bounds": {"preset": "tight"}})");
}

Json Job(Json sets, Json phis) {
  return {{"kind", "pareto"},
          {"spec", {{"optimize", PendulumOptimize()}, {"actuator_sets", sets}, {"phi", phis},
                    {"first_random_starts", 3}, {"restarts_per_point", 0}}},
          {"options", {{"seed", 5}}}};
}

TEST(Pareto, EveryPointMeetsItsBoundAndFullActuationIsExact) {
  const Json out = testing::Run(Job({{1, 2, 3}, {1}}, {0.0, -0.3, -0.6}));
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  const Json& fronts = out["result"]["fronts"];
  ASSERT_EQ(fronts.size(), 2u);
  for (const auto& f : fronts) {
    ASSERT_EQ(f["points"].size(), 3u);
    double last_phi = 1e9;
    for (const auto& p : f["points"]) {
      EXPECT_LT(p["phi"].get<double>(), last_phi);  // swept loose to tight
      last_phi = p["phi"].get<double>();
      if (p["phi_met"].get<bool>()) {
        EXPECT_LE(p["j2"].get<double>(), p["phi"].get<double>() + 1e-6);
      }
    }
  }
  // All three torques: the eigenstate is met (J1 small) at every bound.
  for (const auto& p : fronts[0]["points"]) EXPECT_LT(p["j1"].get<double>(), 1e-3) << p.dump();
  // One torque cannot do as well as three at the same bound (the front moves down with actuators).
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_GT(fronts[1]["points"][k]["j1"].get<double>(), fronts[0]["points"][k]["j1"].get<double>());
  }
}

TEST(Pareto, DominatedPointsAreMarked) {
  std::vector<pareto::FrontPoint> f(3);
  auto set = [](pareto::FrontPoint& p, double j1, double j2) {
    p.best.figures.j_comp = j1;
    p.best.figures.max_unspecified_real = j2;
    p.best.figures.phi_met = true;
  };
  set(f[0], 1.0, -0.5);
  set(f[1], 2.0, -0.4);  // worse in both: dominated
  set(f[2], 3.0, -0.9);
  pareto::MarkDominated(&f);
  EXPECT_FALSE(f[0].dominated);
  EXPECT_TRUE(f[1].dominated);
  EXPECT_FALSE(f[2].dominated);
}

// Appendix G's pendulum with joint torques: the larger set is listed first, so the kind has to
// reorder to seed it from the smaller one.
Json JointJob(Json sets, Json phis, int starts) {
  Json opt = PendulumOptimize();
  opt["model"]["actuation"] = "joint";
  return {{"kind", "pareto"},
          {"spec", {{"optimize", opt}, {"actuator_sets", sets}, {"phi", phis},
                    {"first_random_starts", starts}, {"restarts_per_point", 0}}},
          {"options", {{"seed", 11}, {"threads", 1}}}};
}

TEST(Pareto, MoreActuatorsAreNeverWorseAtTheSameBoundAndFrontsAreMonotoneInPhi) {
  // One random start per front: far from converged, so only construction can give nesting.
  const Json out = testing::Run(JointJob({{2, 3}, {3}}, {0.0, -0.4, -0.8}, 1));
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  const Json& r = out["result"];
  const Json& big = r["fronts"][0];
  const Json& small = r["fronts"][1];
  EXPECT_EQ(big["seeded_from"], Json::array({1}));
  EXPECT_EQ(small["seeded_from"], Json::array());
  ASSERT_EQ(big["points"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const Json& b = big["points"][k];
    const Json& s = small["points"][k];
    ASSERT_EQ(b["phi"], s["phi"]);
    if (!s["phi_met"].get<bool>()) continue;
    EXPECT_TRUE(b["phi_met"].get<bool>()) << b.dump();
    EXPECT_LE(b["j1"].get<double>(), s["j1"].get<double>()) << "phi " << b["phi"];
  }
  for (const auto& f : r["fronts"]) {
    EXPECT_EQ(f["monotone_violation"].get<double>(), 0.0);
    for (std::size_t k = 1; k < f["points"].size(); ++k) {  // looser first: J1 never above a tighter point's
      if (f["points"][k]["phi_met"].get<bool>()) {
        EXPECT_LE(f["points"][k - 1]["j1"].get<double>(), f["points"][k]["j1"].get<double>());
      }
    }
  }
  ASSERT_EQ(r["nesting"].size(), 1u);
  EXPECT_EQ(r["nesting"][0]["smaller"], 1);
  EXPECT_EQ(r["nesting"][0]["larger"], 0);
  EXPECT_TRUE(r["nesting"][0]["holds"].get<bool>()) << r["nesting"].dump();
}

optimize::OptimizeSpec JointSpec(Json set) {
  Json opt = PendulumOptimize();
  opt["model"]["actuation"] = "joint";
  opt["model"]["actuated"] = std::move(set);
  return optimize::ReadOptimizeSpec(Reader(opt, "/spec"));
}

TEST(Pareto, AGivenSeedIsKeptWhenItIsBetterThanTheSweepFinds) {
  // A front's own best design, given back as a seed to a run with a single random start.
  const Json first = testing::Run(JointJob({{3}}, {0.0}, 6));
  ASSERT_EQ(first["status"], "ok") << first.dump(2);
  const Json& best = first["result"]["fronts"][0]["points"][0];
  Json again = JointJob({{3}}, {0.0}, 1);
  again["options"]["seed"] = 99;
  again["spec"]["seeds"] = Json::array({{{"phi", 0.0}, {"parameters", best["parameters"]}}});
  const Json out = testing::Run(again);
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  EXPECT_LE(out["result"]["fronts"][0]["points"][0]["j1"].get<double>(), best["j1"].get<double>());
}

TEST(Pareto, EmbedsASmallerActuatorSetsDesignWithTheSameClosedLoop) {
  const optimize::OptimizeSpec small = JointSpec({3}), big = JointSpec({2, 3});
  Eigen::VectorXd p = optimize::RandomStart(small.problem, 4, 0);
  Eigen::VectorXd q;
  ASSERT_TRUE(pareto::EmbedDesign(*small.problem.model, p, big.problem, &q));
  EXPECT_LT((small.problem.model->ClosedLoop(p) - big.problem.model->ClosedLoop(q)).norm(), 1e-12);
  // The other way only when the dropped torque's gains are zero.
  Eigen::VectorXd back;
  const Eigen::VectorXd r = optimize::RandomStart(big.problem, 4, 1);
  EXPECT_FALSE(pareto::EmbedDesign(*big.problem.model, r, small.problem, &back));
  EXPECT_TRUE(pareto::EmbedDesign(*big.problem.model, q, small.problem, &back));
  EXPECT_LT((back - p).norm(), 1e-15);
}

TEST(Pareto, MonotoneViolationIsTheLargestRiseAsPhiLoosens) {
  std::vector<pareto::FrontPoint> f(3);
  auto set = [](pareto::FrontPoint& p, double phi, double j1) {
    p.phi = phi;
    p.best.figures.j_comp = j1;
    p.best.figures.phi_met = true;
  };
  set(f[0], 0.0, 1.0);
  set(f[1], -0.5, 2.0);
  set(f[2], -1.0, 3.0);
  EXPECT_EQ(pareto::MonotoneViolation(f), 0.0);
  f[0].best.figures.j_comp = 2.5;  // looser than f[1] but worse
  EXPECT_DOUBLE_EQ(pareto::MonotoneViolation(f), 0.5);
  f[1].best.figures.phi_met = false;  // only points that met their bound count
  EXPECT_EQ(pareto::MonotoneViolation(f), 0.0);
}

TEST(Pareto, BadInputsNameTheirField) {
  testing::ExpectError(testing::Run(Job({{1, 4}}, {0.0})), "invalid_spec", "/spec/actuator_sets/0");
  testing::ExpectError(testing::Run(Job({{1}}, Json::array())), "invalid_spec", "/spec/phi");
  Json j = Job({{1}}, {{"from", 0.0}, {"to", -1.0}, {"points", 1}});
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/phi/points");
  j = Job({{1}}, {0.0});
  j["spec"]["optimize"]["targets"] = Json::array();
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/optimize/targets");
  j = Job({{1}}, {0.0});
  j["spec"]["sweep"] = 1;
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/sweep");
  j = Job({{1}}, {0.0});
  j["spec"]["polish_rounds"] = -1;
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/polish_rounds");
  j = Job({{1}}, {0.0});
  j["spec"]["backward_pass"] = "yes";
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/backward_pass");
  j = Job({{1}}, {0.0});
  j["spec"]["seeds"] = Json::parse(R"([{"phi": -0.5, "parameters": {"M1": 0.02}}])");
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/seeds/0/phi");
  j["spec"]["seeds"] = Json::parse(R"([{"phi": 0, "parameters": {"M9": 0.02}}])");
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/seeds/0/parameters/M9");
  j["spec"]["seeds"] = Json::parse(R"([{"phi": 0, "front": 1, "parameters": {}}])");
  testing::ExpectError(testing::Run(j), "invalid_spec", "/spec/seeds/0/front");
}

}  // namespace
}  // namespace modeshaper
