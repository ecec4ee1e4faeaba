// delta (eq. 113) against independent brute force on seeded random structures, and its
// invariance under a change of constraint basis.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "modeshaper/shape/shapeability.h"

namespace modeshaper::shape {
namespace {

struct Random {
  explicit Random(std::uint64_t seed) : rng(seed) {}
  int Int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
  double Coef() { return std::normal_distribution<double>(0.0, 1.0)(rng); }
  std::mt19937_64 rng;
};

// n x n structure: each row gets some non-fixed entries; constraints tie 1-3 rows. With
// `disjoint`, no entry appears in two constraints (then the written basis exposes every tie).
Structure RandomStructure(Random& r, bool disjoint) {
  Structure s;
  s.states = r.Int(2, 5);
  const int n = s.states;
  s.rows.assign(static_cast<std::size_t>(n), RowInfo{"z", RowTreatment::kCounted, -1});
  std::vector<std::vector<int>> by_row(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int f = r.Int(0, 10) == 0 ? 0 : r.Int(1, n);
    std::vector<int> cols(static_cast<std::size_t>(n));
    for (int c = 0; c < n; ++c) cols[static_cast<std::size_t>(c)] = c;
    std::shuffle(cols.begin(), cols.end(), r.rng);
    for (int k = 0; k < f; ++k) {
      by_row[static_cast<std::size_t>(i)].push_back(static_cast<int>(s.entries.size()));
      s.entries.emplace_back(i, cols[static_cast<std::size_t>(k)]);
    }
  }
  std::vector<bool> used(s.entries.size(), false);
  const int m = r.Int(0, disjoint ? 6 : 7);
  for (int k = 0; k < m; ++k) {
    StructureConstraint c;
    const int span = r.Int(1, std::min(3, n));
    for (int t = 0; t < span; ++t) {
      const auto& row = by_row[static_cast<std::size_t>(r.Int(0, n - 1))];
      if (row.empty()) continue;
      const int e = row[static_cast<std::size_t>(r.Int(0, static_cast<int>(row.size()) - 1))];
      if (disjoint && used[static_cast<std::size_t>(e)]) continue;
      bool dup = false;
      for (const auto& term : c.terms) dup = dup || term.first == e;
      if (dup) continue;
      used[static_cast<std::size_t>(e)] = true;
      c.terms.emplace_back(e, r.Coef());
    }
    if (!c.terms.empty()) s.constraints.push_back(c);
  }
  return s;
}

Eigen::MatrixXd Matrix(const Structure& s) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(s.constraints.size()),
                                            static_cast<Eigen::Index>(s.entries.size()));
  for (std::size_t k = 0; k < s.constraints.size(); ++k)
    for (const auto& [e, coef] : s.constraints[k].terms) c(static_cast<Eigen::Index>(k), e) += coef;
  return c;
}

int Rank(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return 0;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(m);
  lu.setThreshold(1e-9);
  return static_cast<int>(lu.rank());
}

// Hall-type rank formula, by enumerating every set R of rows:
// delta = max s such that c(R) <= sum_{i in R} (f_i - s), c(R) = rank C - rank C[:, not R].
int BruteForceRankFormula(const Structure& s) {
  const int n = s.states;
  const Eigen::MatrixXd c = Matrix(s);
  const int r = Rank(c);
  std::vector<int> f(static_cast<std::size_t>(n), 0);
  for (const auto& e : s.entries) ++f[static_cast<std::size_t>(e.first)];
  const int top = *std::min_element(f.begin(), f.end());
  for (int sv = top; sv >= 0; --sv) {
    bool ok = true;
    for (int mask = 1; mask < (1 << n) && ok; ++mask) {
      std::vector<Eigen::Index> outside;
      int room = 0;
      for (std::size_t e = 0; e < s.entries.size(); ++e)
        if (!(mask & (1 << s.entries[e].first))) outside.push_back(static_cast<Eigen::Index>(e));
      for (int i = 0; i < n; ++i)
        if (mask & (1 << i)) room += f[static_cast<std::size_t>(i)] - sv;
      Eigen::MatrixXd sub(c.rows(), static_cast<Eigen::Index>(outside.size()));
      for (std::size_t q = 0; q < outside.size(); ++q) sub.col(static_cast<Eigen::Index>(q)) = c.col(outside[q]);
      ok = r - Rank(sub) <= room;
    }
    if (ok) return sv;
  }
  return -1;
}

// eq. 113 literally: enumerate every association of each constraint to one of its rows.
int BruteForceAssociations(const Structure& s) {
  const int n = s.states;
  std::vector<int> f(static_cast<std::size_t>(n), 0);
  for (const auto& e : s.entries) ++f[static_cast<std::size_t>(e.first)];
  std::vector<std::vector<int>> rows;
  for (const auto& c : s.constraints) {
    std::vector<int> rs;
    for (const auto& t : c.terms) rs.push_back(s.entries[static_cast<std::size_t>(t.first)].first);
    std::sort(rs.begin(), rs.end());
    rs.erase(std::unique(rs.begin(), rs.end()), rs.end());
    rows.push_back(rs);
  }
  int best = -1;
  std::vector<std::size_t> pick(rows.size(), 0);
  while (true) {
    std::vector<int> load(static_cast<std::size_t>(n), 0);
    for (std::size_t k = 0; k < rows.size(); ++k) ++load[static_cast<std::size_t>(rows[k][pick[k]])];
    int worst = s.states;
    for (int i = 0; i < n; ++i) worst = std::min(worst, f[static_cast<std::size_t>(i)] - load[static_cast<std::size_t>(i)]);
    best = std::max(best, worst);
    std::size_t k = 0;
    while (k < rows.size() && ++pick[k] == rows[k].size()) pick[k++] = 0;
    if (k == rows.size()) break;
  }
  return std::max(best, 0);
}

TEST(Shapeability, MatchesTheRowSubsetRankFormulaOnRandomStructures) {
  Random r(20261212);
  for (int trial = 0; trial < 400; ++trial) {
    const Structure s = RandomStructure(r, /*disjoint=*/false);
    const ShapeabilityReport rep = Shapeability(s);
    ASSERT_EQ(rep.delta, BruteForceRankFormula(s)) << "trial " << trial;
    EXPECT_GE(rep.delta_as_written, rep.delta) << "trial " << trial;
    // The association is a real one: per-row counts add up to the rank, each constraint sits in
    // one of its own rows, and the minimum free count is delta.
    int total = 0, worst = s.states;
    for (int i = 0; i < s.states; ++i) {
      total += rep.rows[static_cast<std::size_t>(i)].associated;
      worst = std::min(worst, rep.rows[static_cast<std::size_t>(i)].free_after_association);
    }
    EXPECT_EQ(total, rep.rank);
    EXPECT_EQ(worst, rep.delta);
    for (const auto& a : rep.association) {
      if (a.redundant) continue;
      EXPECT_TRUE(std::find(a.rows.begin(), a.rows.end(), a.row) != a.rows.end());
      EXPECT_EQ(s.entries[static_cast<std::size_t>(a.pivot_entry)].first, a.row);
    }
  }
}

TEST(Shapeability, EqualsEnumeratedAssociationsWhenConstraintsHaveDisjointSupports) {
  Random r(7);
  int with_cross_row = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Structure s = RandomStructure(r, /*disjoint=*/true);
    const ShapeabilityReport rep = Shapeability(s);
    const int brute = BruteForceAssociations(s);
    ASSERT_EQ(rep.delta, brute) << "trial " << trial;
    ASSERT_EQ(rep.delta_as_written, brute) << "trial " << trial;
    with_cross_row += rep.cross_row > 0;
  }
  EXPECT_GT(with_cross_row, 100);  // the sample really exercises cross-row association
}

TEST(Shapeability, IsInvariantUnderRecombinationOfConstraints) {
  Random r(99);
  int written_moved = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Structure s = RandomStructure(r, /*disjoint=*/false);
    const ShapeabilityReport base = Shapeability(s);
    // Replace the constraints by random invertible combinations of them.
    const auto m = static_cast<Eigen::Index>(s.constraints.size());
    Eigen::MatrixXd t(m, m);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < m; ++j) t(i, j) = r.Coef();
    const Eigen::MatrixXd c = t * Matrix(s);
    Structure mixed = s;
    for (Eigen::Index k = 0; k < m; ++k) {
      mixed.constraints[static_cast<std::size_t>(k)].terms.clear();
      for (Eigen::Index e = 0; e < c.cols(); ++e)
        if (c(k, e) != 0.0) mixed.constraints[static_cast<std::size_t>(k)].terms.emplace_back(static_cast<int>(e), c(k, e));
    }
    const ShapeabilityReport rep = Shapeability(mixed);
    ASSERT_EQ(rep.delta, base.delta) << "trial " << trial;
    EXPECT_EQ(rep.rank, base.rank);
    EXPECT_EQ(rep.cross_row, base.cross_row);
    written_moved += rep.delta_as_written != base.delta_as_written;
  }
  EXPECT_GT(written_moved, 0);  // eq. 113 as written does depend on the basis
}

TEST(Shapeability, ExposesATieHiddenByTheWrittenBasis) {
  // x1 + x2 = 0 and x1 + x2 + x3 = 0 imply x3 = 0: row 3 keeps nothing, although eq. 113 as
  // written can put the two constraints on rows 1 and 2.
  Structure s;
  s.states = 3;
  s.rows.assign(3, RowInfo{"z", RowTreatment::kCounted, -1});
  s.entries = {{0, 0}, {0, 1}, {1, 0}, {1, 1}, {2, 2}};
  s.constraints = {{{{0, 1.0}, {2, 1.0}}, 0, "a"}, {{{0, 1.0}, {2, 1.0}, {4, 1.0}}, 0, "b"}};
  const ShapeabilityReport rep = Shapeability(s);
  EXPECT_EQ(rep.delta, 0);
  EXPECT_EQ(rep.delta_as_written, 1);
  EXPECT_EQ(rep.rows[2].within_row_rank, 1);
  EXPECT_EQ(rep.rows[2].free_after_association, 0);
}

TEST(Shapeability, IsZeroWhenACountedRowHasNoFreeEntry) {
  Structure s;
  s.states = 3;
  s.rows.assign(3, RowInfo{"z", RowTreatment::kCounted, -1});
  s.entries = {{0, 0}, {0, 1}, {0, 2}, {2, 0}, {2, 1}, {2, 2}};
  const ShapeabilityReport rep = Shapeability(s);
  EXPECT_EQ(rep.delta, 0);
  EXPECT_EQ(rep.bottleneck_rows, std::vector<int>{1});
  // The same row embedded as kinematic is not counted.
  s.rows[1].treatment = RowTreatment::kKinematicEmbedded;
  EXPECT_EQ(Shapeability(s).delta, 3);
}

}  // namespace
}  // namespace modeshaper::shape
