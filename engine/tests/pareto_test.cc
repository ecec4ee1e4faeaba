#include <gtest/gtest.h>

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
}

}  // namespace
}  // namespace modeshaper
