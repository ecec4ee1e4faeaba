// The `shapeability` job kind: pendulum cases of the thesis' Table V, structures given directly,
// range of shapeability, and typed errors for bad input.
#include <gtest/gtest.h>

#include "test_util.h"

namespace modeshaper {
namespace {

using testing::ExpectError;


Json Job(Json spec) { return {{"kind", "shapeability"}, {"spec", std::move(spec)}}; }

Json Pendulum(Json actuated) {
  return {{"type", "pendulum_chain"}, {"links", 3}, {"actuated", std::move(actuated)}, {"actuation", "link"}};
}

Json Affine(int n, Json free, Json equalities, Json a0 = Json()) {
  if (a0.is_null()) {
    a0 = {{"rows", n}, {"cols", n}, {"data", Json(std::vector<double>(static_cast<std::size_t>(n * n), 0.0))}};
  }
  return {{"type", "affine"}, {"a0", a0}, {"free", std::move(free)}, {"equalities", std::move(equalities)}};
}

TEST(ShapeabilityKind, DerivesThreeLinkPendulumDeltaFromTheJacobian) {
  // Joint torques removed from the constrained end: {1,2,3}, {2,3}, {3}, {}.
  const std::vector<std::pair<Json, int>> cases = {
      {Json::array(), 3}, {Json::array({3}), 4}, {Json::array({2, 3}), 5}, {Json::array({1, 2, 3}), 6}};
  for (const auto& [act, delta] : cases) {
    const Json r = testing::Run(Job({{"model", Pendulum(act)}, {"eigenstates", 2}}));
    ASSERT_EQ(r["status"], "ok") << r.dump(2);
    const Json& x = r["result"];
    EXPECT_EQ(x["delta"], delta) << act.dump();
    EXPECT_EQ(x["verdict"], "shapeable");
    EXPECT_EQ(x["structure"]["source"], "jacobian");
    // Kinematic rows are embedded, dynamic rows counted; the free parameters per row found by
    // the association equal the Jacobian rank of that row.
    for (int i = 0; i < 6; ++i) {
      const Json& row = x["rows"][static_cast<std::size_t>(i)];
      EXPECT_EQ(row["treatment"], i < 3 ? "counted" : "kinematic_embedded") << row.dump();
      EXPECT_EQ(row["free_parameters"], row["jacobian_rank"]) << row.dump();
    }
    EXPECT_LT(x["jacobian"]["sigma_first_dropped_relative"].get<double>(), 1e-12);
    EXPECT_GT(x["jacobian"]["sigma_last_kept_relative"].get<double>(), 1e-5);
  }
}

TEST(ShapeabilityKind, ReproducesTableVZeroActuatorCountOnTheMomentBalanceForm) {
  // eq. 94 with no torques as the thesis counts it: velocity columns 0, D(1,3) = D(3,1) = 0, the
  // shared springs tie D(1,2) = D(2,1) and D(2,3) = D(3,2): delta = 1.
  const Json free = {{1, 4}, {1, 5}, {2, 4}, {2, 5}, {2, 6}, {3, 5}, {3, 6}};
  const Json eqs = {{{"terms", {{1, 5, 1.0}, {2, 4, -1.0}}}}, {{"terms", {{2, 6, 1.0}, {3, 5, -1.0}}}}};
  Json a0 = {{"rows", 6}, {"cols", 6}, {"data", Json(std::vector<double>(36, 0.0))}};
  for (int i = 0; i < 3; ++i) a0["data"][static_cast<std::size_t>((3 + i) * 6 + i)] = 1.0;
  const Json r = testing::Run(Job({{"model", Affine(6, free, eqs, a0)}, {"eigenstates", 2}}));
  ASSERT_EQ(r["status"], "ok") << r.dump(2);
  EXPECT_EQ(r["result"]["delta"], 1);
  EXPECT_EQ(r["result"]["verdict"], "unshapeable");
  EXPECT_EQ(r["result"]["rows"][3]["treatment"], "kinematic_embedded");
  EXPECT_EQ(r["result"]["rows"][3]["derived_from"], "z1");
  EXPECT_EQ(r["result"]["structure"]["cross_row_rank"], 2);
}

TEST(ShapeabilityKind, ReturnsTheWinningAssociationOfCrossRowConstraints) {
  // Row 1 has one free entry, row 2 three, row 3 two: the tie must go to row 2.
  const Json free = {{1, 1}, {2, 1}, {2, 2}, {2, 3}, {3, 1}, {3, 2}};
  const Json eqs = {{{"terms", {{1, 1, 1.0}, {2, 2, 2.0}}}, {"rhs", 1.0}}};
  const Json r = testing::Run(Job({{"model", Affine(3, free, eqs)}, {"kinematic", "none"}}));
  ASSERT_EQ(r["status"], "ok") << r.dump(2);
  const Json& a = r["result"]["association"][0];
  EXPECT_EQ(a["rows"], Json::array({1, 2}));
  EXPECT_EQ(a["row"], 2);
  EXPECT_EQ(a["pivot_entry"], Json::array({2, 2}));
  EXPECT_EQ(a["path"], "/spec/model/equalities/0");
  EXPECT_EQ(r["result"]["delta"], 1);
  EXPECT_EQ(r["result"]["bottleneck_rows"], Json::array({1}));
  EXPECT_EQ(r["result"]["rows"][1]["free_after_association"], 2);
}

TEST(ShapeabilityKind, RangeDropsWhenBoundsBecomeActive) {
  const Json free = {{1, 1}, {1, 2}, {2, 1}, {2, 2}};
  Json model = Affine(2, free, Json::array());
  model["parameters"] = {{"a_1_1", 1.0}, {"a_1_2", 0.5}, {"a_2_1", 0.0}, {"a_2_2", 2.0}};
  const Json range = {{"bounds", {{"a_1_1", {0.0, 1.0}}, {"a_1_2", {0.0, 1.0}}, {"a_2_2", {Json(), 5.0}}}}};
  const Json r = testing::Run(Job({{"model", model}, {"eigenstates", 2}, {"range", range}}));
  ASSERT_EQ(r["status"], "ok") << r.dump(2);
  EXPECT_EQ(r["result"]["delta"], 2);
  const Json& g = r["result"]["range"];
  ASSERT_EQ(g["active_bounds"].size(), 1u);
  EXPECT_EQ(g["active_bounds"][0]["parameter"], "a_1_1");
  EXPECT_EQ(g["active_bounds"][0]["bound"], "upper");
  EXPECT_EQ(g["effective"], 1);
  EXPECT_EQ(g["interval"], Json::array({0, 2}));
  EXPECT_EQ(g["verdict"], "unshapeable");
}

TEST(ShapeabilityKind, RangeOnAPhysicalModelHoldsActiveParameters) {
  // Pendulum with torques on links 2, 3 and every gain at a bound of +-0.1 (Table II): only the
  // physical parameters move, and the effective shapeability falls to the unactuated count.
  Json model = Pendulum(Json::array({2, 3}));
  Json bounds = Json::object();
  Json k = {{"rows", 2}, {"cols", 6}, {"data", Json(std::vector<double>(12, 0.1))}};
  model["gains"] = k;
  for (int g = 1; g <= 12; ++g) bounds["K" + std::to_string(g)] = {-0.1, 0.1};
  const Json r = testing::Run(Job({{"model", model}, {"range", {{"bounds", bounds}}}}));
  ASSERT_EQ(r["status"], "ok") << r.dump(2);
  EXPECT_EQ(r["result"]["range"]["active_bounds"].size(), 12u);
  EXPECT_EQ(r["result"]["range"]["effective"], 3);
  EXPECT_LE(r["result"]["range"]["effective"].get<int>(), r["result"]["delta"].get<int>());
}

TEST(ShapeabilityKind, RejectsAConstraintNamingAMissingEntry) {
  const Json eqs = {{{"terms", {{1, 1, 1.0}, {4, 1, 1.0}}}}};
  ExpectError(testing::Run(Job({{"model", Affine(3, Json::array({{1, 1}}), eqs)}})), "invalid_spec",
              "/spec/model/equalities/0/terms/1");
}

TEST(ShapeabilityKind, RejectsContradictoryEqualities) {
  const Json free = {{1, 1}, {1, 2}, {2, 1}};
  const Json eqs = {{{"terms", {{1, 1, 1.0}, {2, 1, 1.0}}}, {"rhs", 1.0}},
                    {{"terms", {{1, 2, 1.0}}}, {"rhs", 0.0}},
                    {{"terms", {{1, 1, 2.0}, {2, 1, 2.0}, {1, 2, 3.0}}}, {"rhs", 3.0}}};
  ExpectError(testing::Run(Job({{"model", Affine(2, free, eqs)}})), "inconsistent_constraints", "/spec/model/equalities/2");
}

TEST(ShapeabilityKind, RejectsBadFieldsByName) {
  const Json model = Affine(2, Json::array({{1, 1}}), Json::array());
  ExpectError(testing::Run(Job({{"model", model}, {"eigenstates", -1}})), "invalid_spec", "/spec/eigenstates");
  ExpectError(testing::Run(Job({{"model", model}, {"kinematic", {2}}})), "invalid_spec", "/spec/kinematic/0");
  ExpectError(testing::Run(Job({{"model", model}, {"kinematik", "auto"}})), "invalid_spec", "/spec/kinematik");
  ExpectError(testing::Run(Job({{"model", model}, {"range", {{"bounds", {{"a_9_9", {0, 1}}}}}}})), "invalid_spec",
              "/spec/range/bounds/a_9_9");
  ExpectError(testing::Run(Job({{"model", model}, {"range", {{"bounds", {{"a_1_1", {2, 1}}}}}}})), "invalid_spec",
              "/spec/range/bounds/a_1_1");
}

}  // namespace
}  // namespace modeshaper
