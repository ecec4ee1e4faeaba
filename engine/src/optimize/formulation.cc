// Strict (eq. 90) and relaxed (eq. 92) formulations: values and exact first derivatives.
#include "optimize/formulation.h"

#include <atomic>
#include <cmath>
#include <cstdint>

namespace modeshaper::optimize::internal {
namespace {

// The last closed loop each thread built, by the reduced design y that gave it: a pattern
// search poll along one of the relaxed formulation's free eigenstate variables leaves y (so
// A~) unchanged, and rebuilding A~ (mass-matrix solve) was most of such an evaluation. Keyed
// by the DesignNlp's id, so a new problem at a recycled address never reads a stale entry.
struct ClosedLoopCache {
  std::uint64_t owner = 0;
  Eigen::VectorXd y, design;
  Eigen::MatrixXd a;
};
thread_local ClosedLoopCache closed_loop_cache;

// Per-thread storage of an evaluation with derivatives (design, full parameters, the model's
// derivatives), reused across calls.
struct EvaluateScratch {
  Eigen::VectorXd design, full;
  models::Derivatives d;
  Eigen::VectorXd objective_design, objective_full;  // EvaluateObjective
  Eigen::MatrixXcd objective_r;
};
thread_local EvaluateScratch evaluate_scratch;

// One evaluated point of a DesignNlp (by its id) at x, kept per thread.
struct PointCache {
  std::uint64_t owner = 0;
  Eigen::VectorXd x;
  NlpPoint point;
  bool ok = false;

  bool Holds(std::uint64_t id, const Eigen::VectorXd& at) const { return owner == id && x.size() == at.size() && x == at; }
  // Evaluates into the cache and keeps it as the point of (id, at); not kept if it throws.
  template <typename Evaluation>
  bool Fill(std::uint64_t id, const Eigen::VectorXd& at, Evaluation evaluate) {
    owner = 0;
    ok = evaluate(&point);
    x = at;
    owner = id;
    return ok;
  }
};

// The last evaluation with derivatives each thread made: the polish starts from the point at
// which a gradient backend (Ipopt) stopped, where that backend already evaluated the
// derivatives; the same x gives the same point, so reusing it changes nothing but the
// evaluation count.
thread_local PointCache derivative_point_cache;

// The last point the relaxed formulation's EvaluateObjective evaluated (its objective is its
// whole evaluation): pattern search asks for f first and, when it does not reject the point on
// f, for Evaluate at the same x, which takes this one instead of evaluating the point twice.
thread_local PointCache objective_point_cache;

// Per-thread solvers and scratch of the strict evaluation, reused so that an evaluation does
// not reallocate their storage (compute() overwrites every entry it reads: same results).
struct StrictScratch {
  Eigen::EigenSolver<Eigen::MatrixXd> es;  // with eigenvectors (derivatives)
  EigenvalueSolver values;                 // eigenvalues only
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu;
  Eigen::MatrixXcd r, v, w;
  EigenSplit split;
  Eigen::VectorXd wv, g_full, g_design;  // ChainToReduced
  Eigen::MatrixXd gn_dt, gn_re, gn_im;    // GaussNewtonInY
  Eigen::VectorXd gn_rr, gn_ii;
  std::vector<char> gn_twin;
};
thread_local StrictScratch strict_scratch;

std::uint64_t NextNlpId() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinVectorNorm = 1e-8;  // relaxed: a free eigenvector must not vanish
constexpr double kSingularLogDet = -1e3;  // relaxed independence: log det of a singular Gram

double Width(const VariableBound& b) {
  if (std::isfinite(b.lower) && std::isfinite(b.upper) && b.upper > b.lower) return b.upper - b.lower;
  return std::max(b.start_upper - b.start_lower, 1e-12);
}

}  // namespace

DesignNlp::DesignNlp(const OptimizeProblem& p, const std::string& path)
    : problem_(p), map_(p, path), targets_(Targets(p)), id_(NextNlpId()) {
  const int n = p.model->states();
  unspecified_ = n - static_cast<int>(p.targets.size());
  const int ny = map_.reduced();
  const int extra = p.formulation == Formulation::kRelaxed ? unspecified_ * (1 + n) : 0;
  lower_.resize(ny + extra);
  upper_.resize(ny + extra);
  scale_.resize(ny + extra);
  for (int j = 0; j < ny; ++j) {
    const VariableBound& b = p.bounds[static_cast<std::size_t>(map_.independent()[static_cast<std::size_t>(j)])];
    lower_(j) = b.lower;
    upper_(j) = b.upper;
    scale_(j) = Width(b);
  }
  if (extra > 0) {
    // eq. 92: real free eigenvalues with Re lambda <= phi as a bound; eigenvectors in [-1, 1]^N,
    // used normalised (the thesis leaves them unnormalised, which admits the trivial X = 0).
    lower_.segment(ny, unspecified_).setConstant(p.relaxed_eigenvalue_lower);
    upper_.segment(ny, unspecified_).setConstant(p.phi);
    scale_.segment(ny, unspecified_).setConstant(p.phi - p.relaxed_eigenvalue_lower);
    lower_.tail(unspecified_ * n).setConstant(-1.0);
    upper_.tail(unspecified_ * n).setConstant(1.0);
    scale_.tail(unspecified_ * n).setConstant(2.0);
  }
  const int nlin = LinearCount();
  const int neig = p.formulation == Formulation::kStrict ? unspecified_ : 0;
  const int nind = p.formulation == Formulation::kRelaxed && p.relaxed_independence > 0 && unspecified_ > 0 ? 1 : 0;
  c_lower_.resize(nlin + neig + nind);
  c_upper_.resize(nlin + neig + nind);
  for (int k = 0; k < nlin; ++k) {
    const VariableBound& b = p.bounds[static_cast<std::size_t>(map_.dependent()[static_cast<std::size_t>(k)])];
    c_lower_(k) = b.lower;
    c_upper_(k) = b.upper;
  }
  c_lower_.segment(nlin, neig).setConstant(-kInf);
  c_upper_.segment(nlin, neig).setConstant(p.phi);  // eq. 89
  if (nind > 0) {
    independence_row_ = nlin + neig;
    c_lower_(independence_row_) = std::log(p.relaxed_independence);
    c_upper_(independence_row_) = kInf;
    unit_targets_ = targets_.x;
    for (Eigen::Index c = 0; c < unit_targets_.cols(); ++c) unit_targets_.col(c).normalize();
  }
}

Eigen::VectorXd DesignNlp::ToParameters(const Eigen::VectorXd& x) const {
  return FullParameters(problem_, map_.Design(x.head(map_.reduced())));
}

Eigen::VectorXd DesignNlp::FromParameters(const Eigen::VectorXd& full) const {
  Eigen::VectorXd x(variables());
  x.head(map_.reduced()) = map_.Reduce(DesignValues(problem_, full));
  if (problem_.formulation != Formulation::kRelaxed || unspecified_ == 0) return x;
  const int n = problem_.model->states();
  const Eigen::MatrixXd a = problem_.model->ClosedLoop(full);
  Eigen::EigenSolver<Eigen::MatrixXd> es(a);
  const EigenSplit split = SplitEigenvalues(targets_.lambda, es.eigenvalues());
  const int ny = map_.reduced();
  for (int k = 0; k < unspecified_; ++k) {
    const int i = split.unspecified[static_cast<std::size_t>(k)];
    x(ny + k) = std::clamp(es.eigenvalues()(i).real(), problem_.relaxed_eigenvalue_lower, problem_.phi);
    Eigen::VectorXd v = es.eigenvectors().col(i).real();
    // With the independence constraint a complex pair's two free columns start from Re v and
    // Im v (the same real invariant subspace): Re v twice would start them exactly dependent.
    // Without it (eq. 92 as the thesis has it) both take Re v, as before.
    if (independence_row_ >= 0 && es.eigenvalues()(i).imag() < 0) v = es.eigenvectors().col(i).imag();
    if (v.norm() < 1e-6 * es.eigenvectors().col(i).norm()) v = es.eigenvectors().col(i).imag();
    if (!(v.norm() > 0) || !v.allFinite()) v = Eigen::VectorXd::Unit(n, k % n);
    x.segment(ny + unspecified_ + k * n, n) = v / v.cwiseAbs().maxCoeff();
  }
  return x;
}

Eigen::VectorXd DesignNlp::ChainToReduced(const Eigen::SparseMatrix<double>& jac, const Eigen::MatrixXd& w) const {
  const auto n = w.rows();
  Eigen::VectorXd& wv = strict_scratch.wv;
  Eigen::VectorXd& g_full = strict_scratch.g_full;
  Eigen::VectorXd& g_design = strict_scratch.g_design;
  wv.resize(n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) wv(i * n + j) = w(i, j);  // row-major vec, as the model
  g_full.noalias() = jac.transpose() * wv;
  g_design.resize(static_cast<Eigen::Index>(problem_.design.size()));
  for (std::size_t k = 0; k < problem_.design.size(); ++k) g_design(static_cast<Eigen::Index>(k)) = g_full(problem_.design[k]);
  if (map_.identity()) return g_design;  // T = I: the product only added zeros
  return map_.t().transpose() * g_design;
}

Eigen::MatrixXd DesignNlp::ReducedJacobian(const Eigen::SparseMatrix<double>& jac) const {
  std::vector<int> column(static_cast<std::size_t>(jac.cols()), -1);
  for (std::size_t k = 0; k < problem_.design.size(); ++k) column[static_cast<std::size_t>(problem_.design[k])] = static_cast<int>(k);
  Eigen::MatrixXd jd = Eigen::MatrixXd::Zero(jac.rows(), static_cast<Eigen::Index>(problem_.design.size()));
  for (int outer = 0; outer < jac.outerSize(); ++outer)
    for (Eigen::SparseMatrix<double>::InnerIterator it(jac, outer); it; ++it) {
      const int c = column[static_cast<std::size_t>(it.col())];
      if (c >= 0) jd(it.row(), c) += it.value();
    }
  if (map_.identity()) return jd;  // T = I (no equalities): a 36 x 24 x 24 product for nothing
  return jd * map_.t();
}

Eigen::MatrixXd DesignNlp::GaussNewtonInY(const Eigen::MatrixXd& day, const Eigen::MatrixXcd& xs) const {
  // dR(i, c)/dy = sum_k dA(i, k)/dy X(k, c): block i of day's rows, times X^T.
  // In real arithmetic (day is real): rows = Xr^T D_i + j Xi^T D_i and Re(rows^H rows) =
  // Re^T Re + Im^T Im. The loops run over y's index innermost (contiguous, so they vectorise);
  // every entry is still summed in the order of the complex products it replaces (k, then c,
  // from 0), so the result is the same bit for bit as the entry-by-entry loops it replaced.
  const auto n = xs.rows();
  const auto m = xs.cols();
  const auto ny = day.cols();
  StrictScratch& sc = strict_scratch;
  Eigen::MatrixXd& dt = sc.gn_dt;  // ny x n: D_i^T
  Eigen::MatrixXd& re = sc.gn_re;  // ny x m: (Xr^T D_i)^T
  Eigen::MatrixXd& im = sc.gn_im;
  Eigen::VectorXd& rr = sc.gn_rr;
  Eigen::VectorXd& ii = sc.gn_ii;
  dt.resize(ny, n);
  re.resize(ny, m);
  im.resize(ny, m);
  rr.resize(ny);
  ii.resize(ny);
  // A column that is the exact conjugate of the one before it (a target and its conjugate)
  // has the same Re rows and negated Im rows, so the same products: they are computed once and
  // added twice, in the order the two columns added them.
  std::vector<char>& twin = sc.gn_twin;  // twin[c]: column c is conj(column c - 1)
  twin.assign(static_cast<std::size_t>(m), 0);
  for (Eigen::Index c = 1; c < m; ++c)
    twin[static_cast<std::size_t>(c)] = !twin[static_cast<std::size_t>(c - 1)] && xs.col(c) == xs.col(c - 1).conjugate();
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(ny, ny);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < n; ++k) dt.col(k) = day.row(i * n + k).transpose();
    for (Eigen::Index c = 0; c < m; ++c) {
      if (twin[static_cast<std::size_t>(c)]) continue;
      double* __restrict r = re.col(c).data();
      double* __restrict q = im.col(c).data();
      for (Eigen::Index b = 0; b < ny; ++b) r[b] = q[b] = 0;
      for (Eigen::Index k = 0; k < n; ++k) {
        const double xr = xs(k, c).real(), xi = xs(k, c).imag();
        const double* __restrict d = dt.col(k).data();
        for (Eigen::Index b = 0; b < ny; ++b) {
          r[b] += xr * d[b];
          q[b] += xi * d[b];
        }
      }
    }
    for (Eigen::Index b = 0; b < ny; ++b) {  // lower triangle a >= b; the products commute exactly
      double* __restrict pr = rr.data();
      double* __restrict pi = ii.data();
      for (Eigen::Index a = b; a < ny; ++a) pr[a] = pi[a] = 0;
      for (Eigen::Index c = 0; c < m; ++c) {
        const double* __restrict r = re.col(c).data();
        const double* __restrict q = im.col(c).data();
        const double rb = r[b], qb = q[b];
        if (c + 1 < m && twin[static_cast<std::size_t>(c + 1)]) {
          for (Eigen::Index a = b; a < ny; ++a) {
            const double tr = r[a] * rb, ti = q[a] * qb;
            pr[a] += tr;
            pr[a] += tr;
            pi[a] += ti;
            pi[a] += ti;
          }
          ++c;  // its twin's terms are added
          continue;
        }
        for (Eigen::Index a = b; a < ny; ++a) {
          pr[a] += r[a] * rb;
          pi[a] += q[a] * qb;
        }
      }
      double* __restrict hb = h.col(b).data();
      for (Eigen::Index a = b; a < ny; ++a) hb[a] += pr[a] + pi[a];
    }
  }
  for (Eigen::Index b = 0; b < ny; ++b)
    for (Eigen::Index a = b + 1; a < ny; ++a) h(b, a) = h(a, b);
  return h;
}

bool DesignNlp::EvaluateObjective(const Eigen::VectorXd& x, double* f) const {
  if (problem_.formulation != Formulation::kStrict) {
    PointCache& cache = objective_point_cache;
    if (!cache.Fill(id_, x, [&](NlpPoint* p) { return EvaluatePoint(x, false, p); })) return false;
    *f = cache.point.f;
    return true;
  }
  EvaluateScratch& s = evaluate_scratch;
  map_.DesignInto(x.head(map_.reduced()), &s.objective_design);
  FullParametersInto(problem_, s.objective_design, &s.objective_full);
  const Eigen::MatrixXd a = problem_.model->ClosedLoop(s.objective_full);
  if (!a.allFinite()) return false;
  ResidualInto(a, targets_.x, targets_.lambda, &s.objective_r);
  const double j = MatrixNorm(s.objective_r, problem_.norm);
  *f = 0.5 * j * j;
  return std::isfinite(*f);
}

bool DesignNlp::HasDerivativePoint(const Eigen::VectorXd& x) const {
  return derivative_point_cache.Holds(id_, x);
}

bool DesignNlp::Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const {
  if (!derivatives) {
    const PointCache& objective = objective_point_cache;
    if (objective.Holds(id_, x)) {
      out->f = objective.point.f;
      out->c = objective.point.c;
      return objective.ok;
    }
    return EvaluatePoint(x, false, out);
  }
  PointCache& cache = derivative_point_cache;
  if (HasDerivativePoint(x)) {
    *out = cache.point;
    return cache.ok;
  }
  cache.Fill(id_, x, [&](NlpPoint* p) { return EvaluatePoint(x, true, p); });
  *out = cache.point;
  return cache.ok;
}

bool DesignNlp::EvaluatePoint(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const {
  const int ny = map_.reduced();
  const auto y = x.head(ny);
  EvaluateScratch& s = evaluate_scratch;
  ClosedLoopCache& cache = closed_loop_cache;
  const Eigen::VectorXd* design = nullptr;
  const Eigen::MatrixXd* a = nullptr;
  if (derivatives) {
    map_.DesignInto(y, &s.design);
    FullParametersInto(problem_, s.design, &s.full);
    s.d = problem_.model->Differentiate(s.full);
    design = &s.design;
    a = &s.d.a;
  } else {
    if (!(cache.owner == id_ && cache.y == y)) {
      cache.owner = id_;
      cache.y = y;
      map_.DesignInto(y, &cache.design);
      FullParametersInto(problem_, cache.design, &s.full);
      cache.a = problem_.model->ClosedLoop(s.full);
    }
    design = &cache.design;
    a = &cache.a;
  }
  if (!a->allFinite()) return false;
  const int nlin = LinearCount();
  out->c.resize(constraints());
  for (int k = 0; k < nlin; ++k) out->c(k) = (*design)(map_.dependent()[static_cast<std::size_t>(k)]);
  if (derivatives) {
    out->hessian.resize(0, 0);
    out->grad.setZero(variables());
    out->jac.setZero(constraints(), variables());
    for (int k = 0; k < nlin; ++k) out->jac.row(k).head(ny) = map_.t().row(map_.dependent()[static_cast<std::size_t>(k)]);
  }
  // (s.d.jacobian is only read when derivatives were asked for, i.e. just computed.)
  const bool ok = problem_.formulation == Formulation::kStrict ? EvaluateStrict(*a, s.d.jacobian, derivatives, out)
                                                               : EvaluateRelaxed(x, *a, s.d.jacobian, derivatives, out);
  return ok && std::isfinite(out->f) && out->c.allFinite() &&
         (!derivatives || (out->grad.allFinite() && out->jac.allFinite() && out->hessian.allFinite()));
}

bool DesignNlp::EvaluateStrict(const Eigen::MatrixXd& a, const Eigen::SparseMatrix<double>& jacobian, bool derivatives,
                               NlpPoint* out) const {
  StrictScratch& sc = strict_scratch;
  Eigen::MatrixXcd& r = sc.r;
  ResidualInto(a, targets_.x, targets_.lambda, &r);
  const double j = MatrixNorm(r, problem_.norm);
  out->f = 0.5 * j * j;  // eq. 90 minimised as J1^2 / 2: same minimiser, smooth at J1 = 0
  if (derivatives && gauss_newton()) out->hessian = GaussNewtonInY(ReducedJacobian(jacobian), targets_.x);
  if (unspecified_ == 0) {
    if (derivatives) out->grad.head(map_.reduced()) = ChainToReduced(jacobian, GradientInA(HalfSquareGradient(r, problem_.norm), targets_.x));
    return true;
  }
  // Eigenvalues only unless derivatives are asked for: the assignment to the targets and the
  // constraints need no eigenvectors (the Schur vectors are not accumulated either).
  Eigen::EigenSolver<Eigen::MatrixXd>& es = sc.es;
  if (derivatives) {
    es.compute(a, true);
    if (es.info() != Eigen::Success) return false;
  } else if (!sc.values.Compute(a)) {
    return false;
  }
  const Eigen::VectorXcd& lambda = derivatives ? es.eigenvalues() : sc.values.values();
  EigenSplit& split = sc.split;
  SplitEigenvaluesInto(targets_.lambda, lambda, &split);
  const int nlin = LinearCount();
  for (int k = 0; k < unspecified_; ++k) out->c(nlin + k) = lambda(split.unspecified[static_cast<std::size_t>(k)]).real();
  if (!derivatives) return true;
  out->grad.head(map_.reduced()) = ChainToReduced(jacobian, GradientInA(HalfSquareGradient(r, problem_.norm), targets_.x));
  // d lambda_i = w_i^H dA v_i with W = V^-1 (rows are the left eigenvectors, w_i^H v_i = 1).
  Eigen::MatrixXcd& v = sc.v;
  Eigen::MatrixXcd& w = sc.w;
  v = es.eigenvectors();
  Eigen::PartialPivLU<Eigen::MatrixXcd>& lu = sc.lu;
  lu.compute(v);
  w = lu.inverse();
  if (!w.allFinite()) return false;
  for (int k = 0; k < unspecified_; ++k) {
    const int i = split.unspecified[static_cast<std::size_t>(k)];
    const Eigen::MatrixXd dlam_da = (w.row(i).transpose() * v.col(i).transpose()).real();
    out->jac.row(nlin + k).head(map_.reduced()) = ChainToReduced(jacobian, dlam_da).transpose();
  }
  return true;
}

bool DesignNlp::EvaluateRelaxed(const Eigen::VectorXd& x, const Eigen::MatrixXd& a,
                                const Eigen::SparseMatrix<double>& jacobian, bool derivatives, NlpPoint* out) const {
  const int n = problem_.model->states();
  const int m = static_cast<int>(targets_.lambda.size());
  const int ny = map_.reduced();
  Eigen::MatrixXcd xs(n, m + unspecified_);
  Eigen::VectorXcd ls(m + unspecified_);
  xs.leftCols(m) = targets_.x;
  ls.head(m) = targets_.lambda;
  Eigen::VectorXd norms(unspecified_);
  for (int k = 0; k < unspecified_; ++k) {
    const Eigen::VectorXd v = x.segment(ny + unspecified_ + k * n, n);
    norms(k) = v.norm();
    if (!(norms(k) > kMinVectorNorm)) return false;
    xs.col(m + k) = (v / norms(k)).cast<std::complex<double>>();
    ls(m + k) = x(ny + k);
  }
  const Eigen::MatrixXcd r = Residual(a, xs, ls);  // eq. 91, all eigenstates
  const double j = MatrixNorm(r, problem_.norm);
  out->f = 0.5 * j * j;
  // Independence of the eigenvector columns: G = X^H X (unit diagonal, det G in (0, 1]),
  // c = log det G, dc = 2 Re tr(G^-1 X^H dX); only the free columns move.
  Eigen::MatrixXcd ginv_xh;  // G^-1 X^H, for the derivatives
  if (independence_row_ >= 0) {
    Eigen::MatrixXcd xu(n, m + unspecified_);
    xu.leftCols(m) = unit_targets_;
    xu.rightCols(unspecified_) = xs.rightCols(unspecified_);
    const Eigen::MatrixXcd gram = xu.adjoint() * xu;
    const Eigen::LLT<Eigen::MatrixXcd> llt(gram);
    double logdet = 0;
    bool pd = llt.info() == Eigen::Success;
    for (Eigen::Index c = 0; pd && c < gram.rows(); ++c) {
      const double l = llt.matrixLLT()(c, c).real();
      pd = l > 0 && std::isfinite(l);
      if (pd) logdet += 2 * std::log(l);
    }
    // Numerically singular (columns exactly dependent): a finite, far violated value for the
    // derivative-free backends' barriers; no derivatives there.
    if (!pd && derivatives) return false;
    out->c(independence_row_) = pd ? std::max(logdet, kSingularLogDet) : kSingularLogDet;
    if (derivatives) ginv_xh = llt.solve(xu.adjoint());
  }
  if (!derivatives) return true;
  if (independence_row_ >= 0) {
    for (int k = 0; k < unspecified_; ++k) {
      const Eigen::VectorXd vt = xs.col(m + k).real();
      const Eigen::VectorXd gv = 2 * ginv_xh.row(m + k).real().transpose();  // dc / d(v / |v|)
      out->jac.row(independence_row_).segment(ny + unspecified_ + k * n, n) = ((gv - vt * vt.dot(gv)) / norms(k)).transpose();
    }
  }
  const Eigen::MatrixXcd g = HalfSquareGradient(r, problem_.norm);
  out->grad.head(ny) = ChainToReduced(jacobian, GradientInA(g, xs));
  if (gauss_newton()) {
    // Jr columns: y (dA~ xs), then per free state k: lambda_k (-v_k) and its raw vector u_k
    // ((A~ - lambda_k I)(I - v v^T) / |u_k|); the free states' residual columns are real.
    const int nv = variables();
    const Eigen::MatrixXd day = ReducedJacobian(jacobian);
    Eigen::MatrixXcd jr = Eigen::MatrixXcd::Zero(static_cast<Eigen::Index>(n) * (m + unspecified_), nv);
    const int cols = m + unspecified_;
    for (int i = 0; i < n; ++i) {
      const Eigen::MatrixXcd rows = xs.transpose() * day.middleRows(static_cast<Eigen::Index>(i) * n, n).cast<std::complex<double>>();
      for (int c = 0; c < cols; ++c) jr.row(i * cols + c).head(ny) = rows.row(c);
    }
    for (int k = 0; k < unspecified_; ++k) {
      const Eigen::VectorXd vt = xs.col(m + k).real();
      const Eigen::MatrixXd dr_du = (a - x(ny + k) * Eigen::MatrixXd::Identity(n, n)) *
                                    (Eigen::MatrixXd::Identity(n, n) - vt * vt.transpose()) / norms(k);
      for (int i = 0; i < n; ++i) {
        const int row = i * cols + m + k;
        jr(row, ny + k) = -vt(i);
        jr.row(row).segment(ny + unspecified_ + k * n, n) = dr_du.row(i).cast<std::complex<double>>();
      }
    }
    out->hessian = (jr.adjoint() * jr).real();
  }
  for (int k = 0; k < unspecified_; ++k) {
    const Eigen::VectorXd vt = xs.col(m + k).real();
    const Eigen::VectorXd gk = g.col(m + k).real();  // the residual of a real eigenstate is real
    out->grad(ny + k) = -gk.dot(vt);
    const Eigen::VectorXd g_vt = a.transpose() * gk - x(ny + k) * gk;
    out->grad.segment(ny + unspecified_ + k * n, n) = (g_vt - vt * vt.dot(g_vt)) / norms(k);
  }
  return true;
}

}  // namespace modeshaper::optimize::internal
