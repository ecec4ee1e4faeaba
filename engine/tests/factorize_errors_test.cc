// Bad factorize / realize jobs give typed errors naming the field, never crashes or NaNs.
#include <cmath>

#include <gtest/gtest.h>

#include "test_util.h"

namespace modeshaper {
namespace {

using testing::ExpectError;


Json Eye(int n) {
  Json data = Json::array();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) data.push_back(i == j ? 0.5 : 0.1 * (i + 1) - 0.05 * j);
  return {{"rows", n}, {"cols", n}, {"data", data}};
}

Json AllFree(int n) {
  Json free = Json::array();
  for (int i = 1; i <= n; ++i)
    for (int j = 1; j <= n; ++j) free.push_back({i, j});
  return free;
}

Json Vectors(int n, int h) {
  Json data = Json::array();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < h; ++k) data.push_back({std::cos(1.3 * i * (k + 1) + k), std::sin(0.7 * i * i + 2.1 * k)});
  return {{"rows", n}, {"cols", h}, {"data", data}};
}

Json Job(int n) {
  Json ev = Json::array();
  for (int k = 0; k < n / 2; ++k) ev.push_back({-0.1, 1.0 + k});
  return {{"kind", "factorize"},
          {"spec", {{"model", {{"type", "affine"}, {"a0", Eye(n)}, {"free", AllFree(n)}}},
                    {"eigenvalues", ev},
                    {"eigenvectors", Vectors(n, n / 2)}}}};
}

TEST(FactorizeErrors, OddStateCountPointsToOptimize) {
  Json job = Job(4);
  job["spec"]["model"]["a0"] = Eye(3);
  job["spec"]["model"]["free"] = AllFree(3);
  const Json r = testing::Run(job);
  ExpectError(r, "odd_state_count", "/spec/model");
  EXPECT_NE(r["error"]["message"].get<std::string>().find("optimize"), std::string::npos);
}

TEST(FactorizeErrors, RepeatedEigenvaluesAreRejected) {
  Json job = Job(6);
  job["spec"]["eigenvalues"][2] = job["spec"]["eigenvalues"][0];
  ExpectError(testing::Run(job), "repeated_eigenvalues", "/spec/eigenvalues/2");
}

TEST(FactorizeErrors, RealEigenvalueEqualsItsConjugate) {
  Json job = Job(4);
  job["spec"]["eigenvalues"][1] = {-0.5, 0.0};
  ExpectError(testing::Run(job), "repeated_eigenvalues", "/spec/eigenvalues/1");
}

TEST(FactorizeErrors, ZeroEigenvectorIsRejected) {
  Json job = Job(4);
  for (int i = 0; i < 4; ++i) job["spec"]["eigenvectors"]["data"][i * 2 + 1] = {0.0, 0.0};
  const Json r = testing::Run(job);
  ExpectError(r, "zero_eigenvector", "/spec/eigenvectors");
  EXPECT_NE(r["error"]["message"].get<std::string>().find("column 2"), std::string::npos);
}

TEST(FactorizeErrors, ContradictoryEqualitiesNameTheEquality) {
  Json job = Job(4);
  job["spec"]["model"]["equalities"] = {{{"terms", {{1, 1, 1.0}, {1, 2, 1.0}}}, {"rhs", 1.0}},
                                        {{"terms", {{1, 1, 2.0}, {1, 2, 2.0}}}, {"rhs", 3.0}}};
  const Json r = testing::Run(job);
  ASSERT_EQ(r["status"], "error");
  EXPECT_EQ(r["error"]["code"], "inconsistent_constraints");
  // Either equality is the culprit given the other; the one missed most is named.
  EXPECT_EQ(r["error"]["path"].get<std::string>().rfind("/spec/model/equalities/", 0), 0u) << r.dump();
}

TEST(FactorizeErrors, TooRigidAStructureCannotPlaceTheEigenvalues) {
  Json job = Job(4);
  job["spec"]["model"]["free"] = {{1, 1}, {2, 2}};
  ExpectError(testing::Run(job), "inconsistent_constraints", "/spec/model");
}

TEST(FactorizeErrors, WrongEigenvalueCountAndShapes) {
  Json job = Job(6);
  job["spec"]["eigenvalues"].erase(2);
  ExpectError(testing::Run(job), "invalid_spec", "/spec/eigenvalues");
  job = Job(6);
  job["spec"]["eigenvectors"] = Vectors(4, 2);
  ExpectError(testing::Run(job), "invalid_spec", "/spec/eigenvectors");
}

TEST(FactorizeErrors, SolverOptionsAreChecked) {
  Json job = Job(4);
  job["spec"]["solver"] = {{"linear_solver", "cholesky"}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/solver/linear_solver");
  job["spec"]["solver"] = {{"step_tolerance", -1.0}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/solver/step_tolerance");
  job["spec"]["solver"] = {{"max_iter", 3}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/solver/max_iter");
  job["spec"].erase("solver");
  job["spec"]["magnitudes"] = {1.0, -2.0};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/magnitudes/1");
}

Json RealizeJob() {
  Json a = {{"rows", 2}, {"cols", 2}, {"data", {-0.2, -4.0, 1.0, 0.0}}};
  return {{"kind", "realize"},
          {"spec", {{"model", {{"type", "mass_chain"}, {"masses", 1}, {"actuated", {1}}}}, {"a_tilde", a}}}};
}

TEST(RealizeJob, OneMassRealisesItsTargetWithLeastGain) {
  const Json r = testing::Run(RealizeJob());
  ASSERT_EQ(r["status"], "ok") << r.dump(1);
  EXPECT_EQ(r["result"]["status"], "converged") << r["result"].dump(1);
  EXPECT_LE(r["result"]["residual"].get<double>(), 1e-9);
}

TEST(RealizeErrors, BadTargetsAndBoundsNameTheField) {
  Json job = RealizeJob();
  job["spec"]["a_tilde"] = Eye(3);
  ExpectError(testing::Run(job), "invalid_spec", "/spec/a_tilde");
  job = RealizeJob();
  job["spec"]["bounds"] = {{"m7", {0.1, 1.0}}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/bounds/m7");
  job["spec"]["bounds"] = {{"m1", {2.0, 1.0}}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/bounds/m1");
  job["spec"]["bounds"] = {{"m1", {-1.0, 1.0}}};
  ExpectError(testing::Run(job), "invalid_spec", "/spec/bounds/m1/0");
  job = RealizeJob();
  job["spec"]["objective"] = "cheapest";
  ExpectError(testing::Run(job), "invalid_spec", "/spec/objective");
}

TEST(RealizeJob, UnreachableFixedEntriesAreReportedInfeasible) {
  Json job = RealizeJob();
  job["spec"]["a_tilde"]["data"][2] = 2.0;  // the kinematic row d x / dt = x_dot is fixed at 1
  const Json r = testing::Run(job);
  ASSERT_EQ(r["status"], "ok") << r.dump(1);
  EXPECT_EQ(r["result"]["status"], "infeasible");
  EXPECT_EQ(r["result"]["mismatched_fixed_entries"].size(), 1u);
}

}  // namespace
}  // namespace modeshaper
