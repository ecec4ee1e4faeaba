// The `optimize` job kind: bad inputs are typed errors naming the field; a run is a result.
#include <gtest/gtest.h>

#include "modeshaper/job.h"
#include "optimize_fixtures.h"

namespace modeshaper {
namespace {

using optimize::testing::PendulumSpec;

Json RunOptimize(const Json& spec) { return RunJob({{"kind", "optimize"}, {"spec", spec}, {"options", {{"seed", 3}}}}); }

void ExpectError(const Json& spec, const std::string& code, const std::string& path) {
  const Json r = RunOptimize(spec);
  ASSERT_EQ(r.value("status", ""), "error") << r.dump();
  EXPECT_EQ(r["error"]["code"], code) << r.dump();
  EXPECT_EQ(r["error"]["path"], path) << r.dump();
}

TEST(OptimizeKind, RejectsPhiAboveATargetsRealPart) {
  Json s = PendulumSpec();
  s["phi"] = -0.05;
  ExpectError(s, "invalid_spec", "/spec/phi");
}

TEST(OptimizeKind, RejectsEmptyTargets) {
  Json s = PendulumSpec();
  s["targets"] = Json::array();
  ExpectError(s, "invalid_spec", "/spec/targets");
}

TEST(OptimizeKind, RejectsContradictoryBounds) {
  Json s = PendulumSpec();
  s["bounds"]["groups"] = {{"mass", {0.05, 0.01}}};
  ExpectError(s, "invalid_spec", "/spec/bounds/groups/mass");
}

TEST(OptimizeKind, RejectsAStartOutsideTheBounds) {
  Json s = PendulumSpec();
  s["starts"] = {{"points", {{{"M1", 0.5}}}}};
  ExpectError(s, "invalid_spec", "/spec/starts/points/0/M1");
}

TEST(OptimizeKind, RejectsANonPositiveMassBound) {
  Json s = PendulumSpec();
  s["bounds"]["parameters"] = {{"M2", {0.0, 0.05}}};
  ExpectError(s, "invalid_spec", "/spec/bounds/parameters/M2");
}

TEST(OptimizeKind, RejectsNonSmoothNormsForIpopt) {
  Json s = PendulumSpec();
  s["norm"] = "one";
  ExpectError(s, "unsupported", "/spec/norm");
}

TEST(OptimizeKind, RejectsUnboundedParametersWithoutAStartRange) {
  Json s = PendulumSpec();
  s.erase("bounds");
  ExpectError(s, "invalid_spec", "/spec/bounds");
}

TEST(OptimizeKind, RejectsPositionsForAModelWithoutKinematicRows) {
  Json s = PendulumSpec();
  s["model"] = {{"type", "affine"}, {"a0", {{"rows", 6}, {"cols", 6}, {"data", std::vector<double>(36, 0.0)}}}};
  ExpectError(s, "invalid_spec", "/spec/targets/0/positions");
}

TEST(OptimizeKind, RejectsUnknownFields) {
  Json s = PendulumSpec();
  s["backend"] = {{"name", "pattern_search"}, {"pol", "gps_2n"}};
  ExpectError(s, "invalid_spec", "/spec/backend/pol");
}

TEST(OptimizeKind, RejectsARelaxedIndependenceOutsideZeroToOne) {
  for (const Json& bad : {Json(-0.1), Json(1.0), Json(2.0), Json("small")}) {
    Json s = PendulumSpec("[1,2]", "tight", "relaxed");
    s["relaxed"] = {{"independence", bad}};
    ExpectError(s, "invalid_spec", "/spec/relaxed/independence");
  }
}

TEST(OptimizeKind, ReadsTheRelaxedIndependence) {
  Json s = PendulumSpec("[1,2]", "tight", "relaxed");
  EXPECT_EQ(optimize::testing::Read(s).problem.relaxed_independence, 0.0);  // off: eq. 92 as written
  s["relaxed"] = {{"independence", 0.01}};
  EXPECT_EQ(optimize::testing::Read(s).problem.relaxed_independence, 0.01);
}

TEST(OptimizeKind, ReadsThePatternSearchStallRule) {
  const optimize::OptimizeSpec on = optimize::testing::Read(PendulumSpec("[1,2]", "tight", "strict", R"("pattern_search")"));
  // Unset: resolved per trial (the hand-over stops when the polish follows, else the final ones).
  EXPECT_FALSE(on.solver.pattern.stall_iterations.has_value());
  EXPECT_FALSE(on.solver.pattern.stall_tolerance.has_value());
  EXPECT_FALSE(on.solver.pattern.mesh_tolerance.has_value());
  EXPECT_EQ(on.solver.pattern.StallIterations(false), 50);
  EXPECT_EQ(on.solver.pattern.StallTolerance(false), 1e-4);
  EXPECT_EQ(on.solver.pattern.MeshTolerance(false), 1e-6);
  const optimize::OptimizeSpec off = optimize::testing::Read(PendulumSpec(
      "[1,2]", "tight", "strict", R"({"name": "pattern_search", "stall_iterations": 0, "stall_tolerance": 1e-6})"));
  EXPECT_EQ(off.solver.pattern.stall_iterations, 0);
  EXPECT_EQ(off.solver.pattern.stall_tolerance, 1e-6);
  Json bad = PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "stall_tolerance": -1})");
  ExpectError(bad, "invalid_spec", "/spec/backend/stall_tolerance");
  const optimize::OptimizeSpec set = optimize::testing::Read(
      PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "mesh_tolerance": 1e-5})"));
  EXPECT_EQ(set.solver.pattern.mesh_tolerance, 1e-5);
  EXPECT_FALSE(set.solver.pattern.stall_iterations.has_value());
  ExpectError(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "mesh_tolerance": 0})"), "invalid_spec",
              "/spec/backend/mesh_tolerance");
  ExpectError(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "mesh_tolerance": "fine"})"),
              "invalid_spec", "/spec/backend/mesh_tolerance");
}

TEST(OptimizeKind, ReadsTheIpoptMuOracle) {
  using MuOracle = optimize::IpoptOptions::MuOracle;
  EXPECT_EQ(optimize::testing::Read(PendulumSpec("[1,2]", "tight", "strict", R"("ipopt")")).solver.ipopt.mu_oracle, MuOracle::kAuto);
  EXPECT_EQ(optimize::testing::Read(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "ipopt", "mu_oracle": "probing"})"))
                .solver.ipopt.mu_oracle,
            MuOracle::kProbing);
  EXPECT_EQ(optimize::testing::Read(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "ipopt", "mu_oracle": "quality_function"})"))
                .solver.ipopt.mu_oracle,
            MuOracle::kQualityFunction);
  ExpectError(PendulumSpec("[1,2]", "tight", "strict", R"({"name": "ipopt", "mu_oracle": "loqo"})"), "invalid_spec",
              "/spec/backend/mu_oracle");
}

TEST(OptimizeKind, RunsAStudyAndReportsEveryTrial) {
  Json s = PendulumSpec("[1,2]", "tight", "strict", R"({"name": "pattern_search", "max_evaluations": 3000})");
  const Json r = RunOptimize(s);
  ASSERT_EQ(r.value("status", ""), "ok") << r.dump().substr(0, 500);
  const Json& out = r["result"];
  EXPECT_EQ(out["trials"].size(), 4u);
  EXPECT_EQ(out["summary"]["trials"], 4);
  EXPECT_TRUE(out["best"]["phi_met"].get<bool>());
  EXPECT_EQ(out["best"]["diagnostics"]["targets"].size(), 2u);
  EXPECT_EQ(out["best"]["diagnostics"]["unspecified_eigenvalues"].size(), 4u);
  EXPECT_EQ(RunOptimize(s)["result"]["summary"]["j_comp"], out["summary"]["j_comp"]);  // seeded: same job, same result
}

}  // namespace
}  // namespace modeshaper
