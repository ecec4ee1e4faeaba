// The `structure` block of a design in results (simulate, realize): which entries of A~ are
// fixed (and at what value), free, or tied to other entries by a linear equality (thesis
// eq. 57 / 72), derived from the model API (FreeEntries, Differentiate, equalities) through
// assign::StructureFromModel, the same structure factorize works on.
#include <cmath>
#include <string>
#include <vector>

#include "modeshaper/assign/factorize.h"
#include "modeshaper/error.h"
#include "modeshaper/models/plant_model.h"

namespace modeshaper::models {
namespace {

constexpr double kPivotTolerance = 1e-10;  // relative to the largest equality coefficient
constexpr double kClean = 1e-12;           // reduced coefficients below this are round-off

Json Entry(int row_major, int n) { return Json::array({row_major / n + 1, row_major % n + 1}); }

// Reduced row echelon form of equality * a_free = rhs: each row solved for its pivot (the
// first remaining free entry, row-major), the pivot's column zero in every other row.
// `sources` tracks which of the structure's equalities each reduced row combines.
// Row-major: the elimination works on whole rows.
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Reduced {
  RowMatrix e;
  Eigen::VectorXd rhs;
  RowMatrix sources;  // reduced rows x original rows
  std::vector<int> pivot;   // position in `free` of each row's pivot
};

Reduced ReducedEchelon(const assign::AffineStructure& s) {
  Reduced r;
  r.e = s.equality;
  r.rhs = s.rhs;
  const Eigen::Index rows = r.e.rows(), cols = r.e.cols();
  r.sources = RowMatrix::Identity(rows, rows);
  const double scale = rows > 0 && cols > 0 ? std::max(1.0, r.e.cwiseAbs().maxCoeff()) : 1.0;
  Eigen::Index row = 0;
  for (Eigen::Index col = 0; col < cols && row < rows; ++col) {
    Eigen::Index best = row;
    r.e.col(col).segment(row, rows - row).cwiseAbs().maxCoeff(&best);
    best += row;
    if (std::abs(r.e(best, col)) <= kPivotTolerance * scale) continue;
    r.e.row(row).swap(r.e.row(best));
    r.sources.row(row).swap(r.sources.row(best));
    std::swap(r.rhs(row), r.rhs(best));
    const double d = r.e(row, col);
    r.e.row(row) /= d;
    r.sources.row(row) /= d;
    r.rhs(row) /= d;
    for (Eigen::Index i = 0; i < rows; ++i) {
      if (i == row || r.e(i, col) == 0.0) continue;
      const double f = r.e(i, col);
      r.e.row(i) -= f * r.e.row(row);
      r.sources.row(i) -= f * r.sources.row(row);
      r.rhs(i) -= f * r.rhs(row);
    }
    r.pivot.push_back(static_cast<int>(col));
    ++row;
  }
  // Independent rows (Reduce kept only those), so row == rows; drop any that vanished anyway.
  r.e.conservativeResize(row, cols);
  r.rhs.conservativeResize(row);
  r.sources.conservativeResize(row, rows);
  r.e = r.e.unaryExpr([](double v) { return std::abs(v) < kClean ? 0.0 : v; });
  return r;
}

}  // namespace

Json ModelStructureJson(const PlantModel& m, const Eigen::VectorXd& p) {
  const int n = m.states();
  Json states = Json::array();
  for (int i = 0; i < n; ++i) {
    const auto& s = m.state_info()[static_cast<std::size_t>(i)];
    states.push_back({{"index", i + 1}, {"name", s.name}, {"unit", s.unit}, {"kinematic", s.kinematic}});
  }
  Json inputs = Json::array();
  const auto info = m.input_info();
  for (std::size_t c = 0; c < info.size(); ++c)
    inputs.push_back({{"index", c + 1}, {"name", info[c].name}, {"unit", info[c].unit}});

  // Entry classes: 0 fixed, 1 free, 2 tied.
  std::vector<int> cls(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  const auto generic = m.FreeEntries();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (generic(i, j)) cls[static_cast<std::size_t>(i * n + j)] = 1;
  Eigen::MatrixXd values = m.ClosedLoop(p);

  Json ties = {{"computed", false}};
  Json equalities = Json::array(), tied = Json::array(), redundant = Json::array();
  bool linearised = false;
  const double dense = static_cast<double>(n) * n * static_cast<double>(m.parameter_count());
  if (dense > kStructureDenseLimit) {
    ties["reason"] = "d vec(A~)/dp is " + std::to_string(n * n) + " x " + std::to_string(m.parameter_count()) +
                     ", above the " + std::to_string(static_cast<long long>(kStructureDenseLimit)) +
                     " dense entries the tie analysis is run for; free entries may still be tied";
  } else {
    try {
      const assign::AffineStructure s = assign::StructureFromModel(m, p, "/model");
      values = s.values;
      for (int e : s.free) cls[static_cast<std::size_t>(e)] = 1;
      const Reduced r = ReducedEchelon(s);
      for (Eigen::Index k = 0; k < r.e.rows(); ++k) {
        const int pivot = s.free[static_cast<std::size_t>(r.pivot[static_cast<std::size_t>(k)])];
        cls[static_cast<std::size_t>(pivot)] = 2;
        Json terms = Json::array(), on = Json::array(), sources = Json::array();
        for (Eigen::Index f = 0; f < r.e.cols(); ++f) {
          if (r.e(k, f) == 0.0) continue;
          const int entry = s.free[static_cast<std::size_t>(f)];
          terms.push_back({entry / n + 1, entry % n + 1, r.e(k, f)});
          if (entry != pivot) on.push_back({entry / n + 1, entry % n + 1, -r.e(k, f)});
        }
        for (Eigen::Index o = 0; o < r.sources.cols(); ++o)
          if (std::abs(r.sources(k, o)) > kClean) sources.push_back(s.labels[static_cast<std::size_t>(o)]);
        equalities.push_back({{"index", k + 1}, {"terms", terms}, {"rhs", r.rhs(k)}, {"sources", sources}});
        tied.push_back({{"entry", Entry(pivot, n)}, {"equality", k + 1}, {"offset", r.rhs(k)}, {"on", on}});
      }
      for (const auto& label : s.redundant) redundant.push_back(label);
      linearised = s.linearised;
      ties = {{"computed", true}};
    } catch (const JobError& e) {
      ties["reason"] = e.what();
    }
  }

  static const char* const kNames[] = {"fixed", "free", "tied"};
  Json classes = Json::array(), fixed = Json::array(), free = Json::array();
  int counts[3] = {0, 0, 0};
  for (int e = 0; e < n * n; ++e) {
    const int c = cls[static_cast<std::size_t>(e)];
    ++counts[c];
    classes.push_back(kNames[c]);
    if (c == 0) fixed.push_back({{"entry", Entry(e, n)}, {"value", values(e / n, e % n)}});
    if (c == 1) free.push_back(Entry(e, n));
  }
  return {{"states", states},
          {"inputs", inputs},
          {"classes", {{"rows", n}, {"cols", n}, {"data", classes}}},
          {"counts", {{"fixed", counts[0]}, {"free", counts[1]}, {"tied", counts[2]}}},
          {"fixed", fixed},
          {"free", free},
          {"tied", tied},
          {"equalities", equalities},
          {"redundant_equalities", redundant},
          {"linearised", linearised},
          {"ties", ties}};
}

}  // namespace modeshaper::models
