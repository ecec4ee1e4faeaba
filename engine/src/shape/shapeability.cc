// eq. 112-113 on a structure: per-row counts, the exact bottleneck association (matroid
// intersection, see balanced_basis.h) and eq. 113 as written (max flow, see max_flow.h).
#include "modeshaper/shape/shapeability.h"

#include <algorithm>
#include <functional>
#include <set>

#include "modeshaper/error.h"
#include "shape/balanced_basis.h"
#include "shape/elimination.h"
#include "shape/max_flow.h"

namespace modeshaper::shape {
namespace {

struct Columns {
  std::vector<int> entry_of_col;   // touched entries only: an entry no constraint names is a loop
  Eigen::MatrixXd matrix;          // constraints x touched entries
};

Columns ConstraintMatrix(const Structure& s) {
  Columns c;
  std::vector<int> col_of_entry(s.entries.size(), -1);
  for (const auto& con : s.constraints)
    for (const auto& [e, coef] : con.terms)
      if (coef != 0.0 && col_of_entry[static_cast<std::size_t>(e)] < 0) {
        col_of_entry[static_cast<std::size_t>(e)] = static_cast<int>(c.entry_of_col.size());
        c.entry_of_col.push_back(e);
      }
  c.matrix = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(s.constraints.size()),
                                   static_cast<Eigen::Index>(c.entry_of_col.size()));
  for (std::size_t k = 0; k < s.constraints.size(); ++k)
    for (const auto& [e, coef] : s.constraints[k].terms)
      if (coef != 0.0) c.matrix(static_cast<Eigen::Index>(k), col_of_entry[static_cast<std::size_t>(e)]) += coef;
  return c;
}

std::vector<int> SupportRows(const Structure& s, const Columns& c, Eigen::Index k) {
  std::set<int> rows;
  for (Eigen::Index j = 0; j < c.matrix.cols(); ++j)
    if (c.matrix(k, j) != 0.0) rows.insert(s.entries[static_cast<std::size_t>(c.entry_of_col[static_cast<std::size_t>(j)])].first);
  return {rows.begin(), rows.end()};
}

// Kuhn's augmenting paths: a perfect matching of the independent constraints onto the pivot
// columns inside the support of C[:, B] (it exists because C[:, B] is nonsingular).
std::vector<int> MatchToPivots(const Eigen::MatrixXd& c, const std::vector<int>& independent,
                               const std::vector<int>& pivots, double tol) {
  const std::size_t r = independent.size();
  std::vector<std::vector<int>> adj(r);
  for (std::size_t k = 0; k < r; ++k) {
    const Eigen::Index row = independent[k];
    const double scale = c.row(row).cwiseAbs().maxCoeff();
    for (std::size_t b = 0; b < pivots.size(); ++b)
      if (std::abs(c(row, pivots[b])) > tol * scale) adj[k].push_back(static_cast<int>(b));
  }
  std::vector<int> owner(pivots.size(), -1), match(r, -1);
  std::vector<char> seen;
  std::function<bool(int)> try_k = [&](int k) {
    for (int b : adj[static_cast<std::size_t>(k)]) {
      if (seen[static_cast<std::size_t>(b)]) continue;
      seen[static_cast<std::size_t>(b)] = 1;
      if (owner[static_cast<std::size_t>(b)] < 0 || try_k(owner[static_cast<std::size_t>(b)])) {
        owner[static_cast<std::size_t>(b)] = k;
        match[static_cast<std::size_t>(k)] = b;
        return true;
      }
    }
    return false;
  };
  for (std::size_t k = 0; k < r; ++k) {
    seen.assign(pivots.size(), 0);
    if (!try_k(static_cast<int>(k))) {
      throw JobError(ErrorCode::kInternal, "", "shapeability: pivot entries do not match the constraints numerically");
    }
  }
  return match;
}

// N_i of eq. 112: dim(span(constraints) ∩ coordinates of row i). With G reduced on the basis B,
// a combination supported in row i uses only pivot rows owned by row i and must vanish on the
// non-pivot columns of the other rows.
std::vector<int> WithinRowRanks(const internal::BalancedBasis& bb, const std::vector<int>& block, int rows, double tol) {
  const Eigen::MatrixXd& g = bb.reduced();
  std::vector<std::vector<Eigen::Index>> owned(static_cast<std::size_t>(rows));
  for (int col : bb.chosen()) owned[static_cast<std::size_t>(block[static_cast<std::size_t>(col)])].push_back(bb.pivot_row(col));
  std::vector<Eigen::Index> nonpivot;
  for (Eigen::Index j = 0; j < g.cols(); ++j)
    if (bb.pivot_row(static_cast<int>(j)) < 0) nonpivot.push_back(j);
  const double scale = std::max(1.0, g.size() > 0 ? g.cwiseAbs().maxCoeff() : 0.0);
  std::vector<int> out(static_cast<std::size_t>(rows), 0);
  for (int i = 0; i < rows; ++i) {
    const auto& k = owned[static_cast<std::size_t>(i)];
    if (k.empty()) continue;
    std::vector<Eigen::Index> cols;
    for (Eigen::Index j : nonpivot)
      if (block[static_cast<std::size_t>(j)] != i) cols.push_back(j);
    Eigen::MatrixXd sub(static_cast<Eigen::Index>(k.size()), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t a = 0; a < k.size(); ++a)
      for (std::size_t b = 0; b < cols.size(); ++b) sub(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = g(k[a], cols[b]);
    // Absolute threshold: a block that should vanish holds only rounding noise, which a
    // threshold relative to its own largest entry would count as rank.
    int rank = 0;
    if (sub.cols() > 0) {
      const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(sub).singularValues();
      while (rank < sv.size() && sv(rank) > tol * scale) ++rank;
    }
    out[static_cast<std::size_t>(i)] = static_cast<int>(k.size()) - rank;
  }
  return out;
}

// eq. 113 literally: each written (independent) constraint goes to one of its rows.
void AsWritten(const std::vector<std::vector<int>>& support, const std::vector<int>& independent,
               const std::vector<int>& f, const std::vector<bool>& counted, int s_hi, ShapeabilityReport* rep) {
  const int n = static_cast<int>(f.size());
  const int m = static_cast<int>(independent.size());
  rep->association_as_written.assign(support.size(), -1);
  for (int s = s_hi; s >= 0; --s) {
    internal::MaxFlow flow(m + n + 2);
    const int source = m + n, sink = m + n + 1;
    std::vector<std::vector<std::pair<int, int>>> edges(static_cast<std::size_t>(m));
    for (int k = 0; k < m; ++k) {
      flow.AddEdge(source, k, 1);
      for (int row : support[static_cast<std::size_t>(independent[static_cast<std::size_t>(k)])])
        edges[static_cast<std::size_t>(k)].emplace_back(row, flow.AddEdge(k, m + row, 1));
    }
    for (int i = 0; i < n; ++i) {
      const int cap = f[static_cast<std::size_t>(i)] - (counted[static_cast<std::size_t>(i)] ? s : 0);
      if (cap > 0) flow.AddEdge(m + i, sink, cap);
    }
    if (flow.Solve(source, sink) < m) continue;
    rep->delta_as_written = s;
    for (int k = 0; k < m; ++k)
      for (const auto& [row, e] : edges[static_cast<std::size_t>(k)])
        if (flow.Flow(e) > 0) rep->association_as_written[static_cast<std::size_t>(independent[static_cast<std::size_t>(k)])] = row;
    return;
  }
}

}  // namespace

ShapeabilityReport Shapeability(const Structure& s, const ShapeabilityOptions& options) {
  const int n = s.states;
  const double tol = options.pivot_tolerance;
  ShapeabilityReport rep;
  std::vector<int> f(static_cast<std::size_t>(n), 0);
  for (const auto& e : s.entries) ++f[static_cast<std::size_t>(e.first)];
  std::vector<bool> counted(static_cast<std::size_t>(n));
  int s_hi = -1;
  for (int i = 0; i < n; ++i) {
    counted[static_cast<std::size_t>(i)] = s.rows[static_cast<std::size_t>(i)].treatment != RowTreatment::kKinematicEmbedded;
    if (counted[static_cast<std::size_t>(i)]) s_hi = s_hi < 0 ? f[static_cast<std::size_t>(i)] : std::min(s_hi, f[static_cast<std::size_t>(i)]);
  }
  if (s_hi < 0) s_hi = 0;  // every row kinematic: nothing left to shape

  const Columns cols = ConstraintMatrix(s);
  const internal::Elimination el = internal::EliminateInOrder(cols.matrix, Eigen::VectorXd(), tol);
  rep.rank = static_cast<int>(el.reduced.rows());
  std::vector<int> block(cols.entry_of_col.size());
  for (std::size_t j = 0; j < block.size(); ++j) block[j] = s.entries[static_cast<std::size_t>(cols.entry_of_col[j])].first;

  int counted_rows = 0, counted_entries = 0;
  for (int i = 0; i < n; ++i)
    if (counted[static_cast<std::size_t>(i)]) {
      ++counted_rows;
      counted_entries += f[static_cast<std::size_t>(i)];
    }
  if (counted_rows > 0) s_hi = std::min(s_hi, std::max(0, (counted_entries - rep.rank) / counted_rows));

  internal::BalancedBasis bb(el.reduced, block, n, tol);
  bool found = false;
  for (int sv = s_hi; sv >= 0 && !found; --sv) {
    std::vector<int> cap(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) cap[static_cast<std::size_t>(i)] = f[static_cast<std::size_t>(i)] - (counted[static_cast<std::size_t>(i)] ? sv : 0);
    if (bb.Grow(cap)) {
      rep.delta = counted_rows > 0 ? sv : 0;
      found = true;
    }
  }
  if (!found) throw JobError(ErrorCode::kInternal, "", "shapeability: no basis of the constraints fits the row counts");
  rep.augmentations = bb.augmentations();

  const std::vector<int> load = bb.Load();
  const std::vector<int> within = WithinRowRanks(bb, block, n, tol);
  rep.rows.resize(static_cast<std::size_t>(n));
  int within_total = 0;
  for (int i = 0; i < n; ++i) {
    auto& rc = rep.rows[static_cast<std::size_t>(i)];
    const auto is = static_cast<std::size_t>(i);
    rc.entries = f[is];
    rc.within_row_rank = within[is];
    rc.free_parameters = f[is] - within[is];
    rc.associated = load[is];
    rc.free_after_association = f[is] - load[is];
    within_total += within[is];
    if (counted[is] && rc.free_after_association == rep.delta) rep.bottleneck_rows.push_back(i);
  }
  rep.cross_row = rep.rank - within_total;

  // The winning association, expressed on the constraints as given.
  const std::vector<int> match = MatchToPivots(cols.matrix, el.independent, bb.chosen(), tol);
  std::vector<std::vector<int>> support(s.constraints.size());
  rep.association.resize(s.constraints.size());
  for (std::size_t k = 0; k < s.constraints.size(); ++k) {
    support[k] = SupportRows(s, cols, static_cast<Eigen::Index>(k));
    rep.association[k].constraint = static_cast<int>(k);
    rep.association[k].rows = support[k];
    rep.association[k].redundant = el.redundant[k];
  }
  for (std::size_t k = 0; k < el.independent.size(); ++k) {
    const int col = bb.chosen()[static_cast<std::size_t>(match[k])];
    auto& a = rep.association[static_cast<std::size_t>(el.independent[k])];
    a.pivot_entry = cols.entry_of_col[static_cast<std::size_t>(col)];
    a.row = block[static_cast<std::size_t>(col)];
  }
  int s_top = 0;
  for (int i = 0, first = 1; i < n; ++i)
    if (counted[static_cast<std::size_t>(i)]) {
      s_top = first ? f[static_cast<std::size_t>(i)] : std::min(s_top, f[static_cast<std::size_t>(i)]);
      first = 0;
    }
  AsWritten(support, el.independent, f, counted, s_top, &rep);
  if (counted_rows == 0) rep.delta_as_written = 0;
  return rep;
}

}  // namespace modeshaper::shape
