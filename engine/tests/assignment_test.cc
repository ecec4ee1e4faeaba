#include "modeshaper/assignment.h"

#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

namespace modeshaper {
namespace {

TEST(Assignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 5, m = n + trial % 3;
    Eigen::MatrixXd c(n, m);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) c(i, j) = u(rng);
    const auto got = MinCostAssignment(c);
    double got_cost = 0;
    for (int i = 0; i < n; ++i) got_cost += c(i, got[i]);
    std::vector<int> cols(m);
    std::iota(cols.begin(), cols.end(), 0);
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < n; ++i) s += c(i, cols[i]);
      best = std::min(best, s);
    } while (std::next_permutation(cols.begin(), cols.end()));
    EXPECT_NEAR(got_cost, best, 1e-9);
    std::vector<int> sorted = got;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  }
}

TEST(Assignment, PairsEigenvaluesByDistanceNotBySorting) {
  Eigen::VectorXcd targets(2), computed(3);
  targets << std::complex<double>(-0.1, 1.5), std::complex<double>(-0.1, -1.5);
  computed << std::complex<double>(-5, 0), std::complex<double>(-0.12, -1.49), std::complex<double>(-0.09, 1.51);
  const auto m = MatchEigenvalues(targets, computed);
  EXPECT_EQ(m[0], 2);
  EXPECT_EQ(m[1], 1);
}

}  // namespace
}  // namespace modeshaper
