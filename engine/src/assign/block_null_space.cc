#include "assign/block_null_space.h"

#include <cmath>
#include <vector>

namespace modeshaper::assign {
namespace {

using RowMajorSparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;

constexpr double kPhaseCut = 1e-20;  // assigned elements' share of |x_k|^2 that still counts as none

// Orthonormal basis of the trailing columns of Q in m = Q R (columns from..rows-1 of Q).
template <typename Qr>
Eigen::MatrixXd TrailingQ(const Qr& qr, Eigen::Index rows, Eigen::Index from) {
  Eigen::MatrixXd pick = Eigen::MatrixXd::Zero(rows, rows - from);
  pick.bottomRows(rows - from).setIdentity();
  return qr.householderQ() * pick;
}

}  // namespace

BlockNullSpace ComputeBlockNullSpace(const DualDomainSystem& sys, const SparseMatrix& j, const Eigen::VectorXd& y,
                                     double tolerance, bool pin_phases) {
  const int n = sys.n(), h = sys.modes();
  const Eigen::Index cols = j.cols();
  const int eq0 = n * n + h;
  const Eigen::Index e = j.rows() - eq0;
  // Column map: the free entries of A~ (the arrow) get slots 0..F-1; mode columns a local index.
  std::vector<int> col_mode(static_cast<std::size_t>(cols), -1), col_local(static_cast<std::size_t>(cols), -1);
  std::vector<std::vector<int>> mode_cols(static_cast<std::size_t>(h));
  for (int k = 0; k < h; ++k) {
    auto& mc = mode_cols[static_cast<std::size_t>(k)];
    auto add = [&](int index) {
      const int c = sys.column(index);
      if (c < 0) return;
      col_mode[static_cast<std::size_t>(c)] = k;
      col_local[static_cast<std::size_t>(c)] = static_cast<int>(mc.size());
      mc.push_back(c);
    };
    for (int i = 0; i < n; ++i) add(sys.XRe(k, i));
    for (int i = 0; i < n; ++i) add(sys.XIm(k, i));
    add(sys.Gamma(k));
  }
  std::vector<int> arrow;  // J columns of the free entries (and anything not in a mode block)
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (col_mode[static_cast<std::size_t>(c)] >= 0) continue;
    col_local[static_cast<std::size_t>(c)] = static_cast<int>(arrow.size());
    arrow.push_back(static_cast<int>(c));
  }
  const auto f = static_cast<Eigen::Index>(arrow.size());
  const Eigen::Index m = 2 * n + 1;  // rows of one mode block

  const RowMajorSparse jr = j;
  auto mode_row = [&](Eigen::Index r, int* k) -> Eigen::Index {
    if (r < n * n) {
      *k = static_cast<int>(r / (2 * n));
      return r % (2 * n);
    }
    *k = static_cast<int>(r - n * n);
    return 2 * n;
  };

  std::vector<Eigen::ColPivHouseholderQR<Eigen::MatrixXd>> qrs(static_cast<std::size_t>(h));
  std::vector<SparseMatrix> b(static_cast<std::size_t>(h));
  std::vector<Eigen::MatrixXd> compat;
  Eigen::Index compat_rows = 0, rank = 0;
  for (int k = 0; k < h; ++k) {
    const auto& mc = mode_cols[static_cast<std::size_t>(k)];
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(mc.size()));
    std::vector<Eigen::Triplet<double>> bt;
    auto scan = [&](Eigen::Index r) {
      int kk = 0;
      const Eigen::Index lr = mode_row(r, &kk);
      for (RowMajorSparse::InnerIterator it(jr, r); it; ++it) {
        const auto c = static_cast<std::size_t>(it.col());
        if (col_mode[c] == k) d(lr, col_local[c]) += it.value();
        else if (col_mode[c] < 0) bt.emplace_back(static_cast<int>(lr), col_local[c], it.value());
      }
    };
    for (Eigen::Index r = 2 * n * k; r < 2 * n * (k + 1); ++r) scan(r);
    scan(n * n + k);
    if (pin_phases) {
      // Phase direction j*x_k over the mode's remaining columns; projected out only when the
      // assigned elements of x_k carry none of it (else they already pin the phase).
      Eigen::VectorXd p = Eigen::VectorXd::Zero(d.cols());
      double cut = 0;
      for (int i = 0; i < n; ++i) {
        const double re = y(sys.XRe(k, i)), im = y(sys.XIm(k, i));
        const int cr = sys.column(sys.XRe(k, i)), ci = sys.column(sys.XIm(k, i));
        if (cr >= 0) p(col_local[static_cast<std::size_t>(cr)]) = -im;
        else cut += im * im;
        if (ci >= 0) p(col_local[static_cast<std::size_t>(ci)]) = re;
        else cut += re * re;
      }
      const double pn = p.squaredNorm();
      if (pn > 0 && cut <= kPhaseCut * pn) {
        p /= std::sqrt(pn);
        d -= (d * p) * p.transpose();
      }
    }
    auto& qr = qrs[static_cast<std::size_t>(k)];
    qr.setThreshold(tolerance);
    qr.compute(d);
    rank += qr.rank();
    SparseMatrix& bk = b[static_cast<std::size_t>(k)];
    bk.resize(m, f);
    bk.setFromTriplets(bt.begin(), bt.end());
    if (qr.rank() < m) {
      const Eigen::MatrixXd u = TrailingQ(qr, m, qr.rank());  // left null space of D_k
      compat.push_back((bk.transpose() * u).transpose());
      compat_rows += compat.back().rows();
    }
  }

  // The free entries' conditions: eq. 72 and the compatibility rows, normalised.
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(e + compat_rows, f);
  for (Eigen::Index q = 0; q < e; ++q)
    for (RowMajorSparse::InnerIterator it(jr, eq0 + q); it; ++it) g(q, col_local[static_cast<std::size_t>(it.col())]) += it.value();
  {
    Eigen::Index at = e;
    for (const auto& c : compat) {
      g.middleRows(at, c.rows()) = c;
      at += c.rows();
    }
  }
  for (Eigen::Index r = 0; r < g.rows(); ++r) {
    const double norm = g.row(r).norm();
    if (norm > 0) g.row(r) /= norm;
  }
  Eigen::MatrixXd na;
  if (g.rows() == 0) {
    na = Eigen::MatrixXd::Identity(f, f);
  } else {
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qg(g.transpose());
    qg.setThreshold(tolerance);
    rank += qg.rank();
    na = TrailingQ(qg, f, qg.rank());
  }
  const Eigen::Index da = na.cols();
  Eigen::Index d = da;
  for (const auto& qr : qrs) d += qr.cols() - qr.rank();

  BlockNullSpace out;
  out.rank = rank;
  out.rows = j.rows();
  out.z = Eigen::MatrixXd::Zero(cols, d);
  for (Eigen::Index a = 0; a < f; ++a) out.z.row(arrow[static_cast<std::size_t>(a)]).head(da) = na.row(a);
  Eigen::Index offset = da;
  for (int k = 0; k < h; ++k) {
    const auto& qr = qrs[static_cast<std::size_t>(k)];
    const auto& mc = mode_cols[static_cast<std::size_t>(k)];
    const Eigen::Index r = qr.rank(), c = qr.cols();
    Eigen::MatrixXd local = Eigen::MatrixXd::Zero(c, d);
    if (r > 0) {
      // Basic solution of D_k dx = -B_k N_a (exact on range(D_k), which compatibility ensures).
      Eigen::MatrixXd rhs = -(b[static_cast<std::size_t>(k)] * na);
      rhs.applyOnTheLeft(qr.householderQ().adjoint());
      Eigen::MatrixXd sol = Eigen::MatrixXd::Zero(c, da);
      sol.topRows(r) = qr.matrixR().topLeftCorner(r, r).triangularView<Eigen::Upper>().solve(rhs.topRows(r));
      local.leftCols(da) = qr.colsPermutation() * sol;
    }
    if (r < c) {
      Eigen::MatrixXd v = Eigen::MatrixXd::Zero(c, c - r);
      if (r > 0) v.topRows(r) = -qr.matrixR().topLeftCorner(r, r).triangularView<Eigen::Upper>().solve(qr.matrixR().topRightCorner(r, c - r));
      v.bottomRows(c - r).setIdentity();
      local.middleCols(offset, c - r) = qr.colsPermutation() * v;
      offset += c - r;
    }
    for (std::size_t l = 0; l < mc.size(); ++l) out.z.row(mc[l]) = local.row(static_cast<Eigen::Index>(l));
  }
  // Orthonormal columns (Gram + Cholesky; the basis is well conditioned enough by construction).
  if (d > 0) {
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(d, d);
    gram.selfadjointView<Eigen::Lower>().rankUpdate(out.z.transpose());
    Eigen::LLT<Eigen::MatrixXd> llt(gram);
    if (llt.info() == Eigen::Success) {
      llt.matrixU().solveInPlace<Eigen::OnTheRight>(out.z);
    } else {
      Eigen::HouseholderQR<Eigen::MatrixXd> qz(out.z);
      out.z = qz.householderQ() * Eigen::MatrixXd::Identity(cols, d);
    }
  }
  return out;
}

}  // namespace modeshaper::assign
