#include "modeshaper/caterpillar/inverse_dynamics.h"

#include <cmath>
#include <limits>

#include "caterpillar/lsi.h"

namespace modeshaper::caterpillar {
namespace {

double MeanLength(const CaterpillarModel& m) {
  double s = 0;
  for (const Link& l : m.links) s += l.length;
  return s / m.LinkCount();
}

// Proleg at a joint, or -1.
int ProlegAt(const CaterpillarModel& m, int joint) {
  for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
    if (m.prolegs[p].joint == joint) return static_cast<int>(p);
  }
  return -1;
}

double OffsetAt(const CaterpillarModel& m, int joint) {
  const int p = ProlegAt(m, joint);
  return p < 0 ? 0.0 : m.prolegs[static_cast<std::size_t>(p)].offset;
}

// Scale of each unknown: forces in body weights, torques in body weight x mean length.
Eigen::VectorXd UnknownScale(const CaterpillarModel& m) {
  const UnknownLayout lay{m.LinkCount()};
  const double bw = m.BodyWeight();
  Eigen::VectorXd s = Eigen::VectorXd::Constant(lay.Size(), bw);
  for (int k = 1; k <= m.LinkCount(); ++k) s(lay.Torque(k)) = bw * MeanLength(m);
  return s;
}

Eigen::VectorXd RowScale(const CaterpillarModel& m) {
  const double bw = m.BodyWeight();
  Eigen::VectorXd s(3 * m.LinkCount());
  for (int k = 0; k < m.LinkCount(); ++k) s.segment<3>(3 * k) << bw, bw, bw * MeanLength(m);
  return s;
}

bool LinkSupported(const CaterpillarModel& m, const std::vector<bool>& stance, int link, CompressionRule rule) {
  bool has_proleg = false;
  for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
    const int j = m.prolegs[p].joint;
    if (j != link - 1 && j != link) continue;
    has_proleg = true;
    if (stance[p]) return true;
  }
  return rule == CompressionRule::kSwingLinks && !has_proleg;
}

// The substrate can only set the axial force at a joint between two gripping prolegs; on a free
// overhang (no grip behind, or none ahead up to the thorax) statics alone fix F_joint, and
// imposing compression there would contradict equilibrium.
bool GrippedOnBothSides(const CaterpillarModel& m, const std::vector<bool>& stance, int joint) {
  bool behind = false, ahead = false;
  for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
    if (!stance[p]) continue;
    behind = behind || m.prolegs[p].joint < joint;
    ahead = ahead || m.prolegs[p].joint > joint;
  }
  return behind && ahead;
}

}  // namespace

Eigen::MatrixXd EquilibriumMatrix(const CaterpillarModel& m, const Pose& pose) {
  const int n = m.LinkCount();
  const UnknownLayout lay{n};
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3 * n, lay.Size());
  for (int k = 1; k <= n; ++k) {
    const int row = 3 * (k - 1);
    const double th = pose.angles(k - 1), half = 0.5 * pose.lengths(k - 1);
    const Eigen::Vector2d up = PerpUnit(th), ua = AxialUnit(th);
    // eq. (1): F_{k-1} - F_k + R_{k-1} + R_k.
    if (k > 1) a.block<2, 2>(row, lay.Force(k - 1)) += Eigen::Matrix2d::Identity();
    a.block<2, 2>(row, lay.Force(k)) -= Eigen::Matrix2d::Identity();
    a.block<2, 2>(row, lay.Reaction(k - 1)) += Eigen::Matrix2d::Identity();
    if (k < n) a.block<2, 2>(row, lay.Reaction(k)) += Eigen::Matrix2d::Identity();
    // eq. (2), moments about the centre (counter-clockwise positive). F_{k-1} acts at the
    // posterior joint, -F_k at the anterior one: both give +(L/2) u_perp . F. A reaction acts at
    // its foot, `offset` along u_perp from the joint: (L/2) u_perp . (R_{k-1} - R_k) +
    // H u_par . (R_{k-1} + R_k). See docs/kinds/inverse_dynamics.md for the signs eq. 2 slips on.
    if (k > 1) {
      a(row + 2, lay.Torque(k - 1)) += 1;
      a.block<1, 2>(row + 2, lay.Force(k - 1)) += half * up.transpose();
    }
    a(row + 2, lay.Torque(k)) -= 1;
    a.block<1, 2>(row + 2, lay.Force(k)) += half * up.transpose();
    a.block<1, 2>(row + 2, lay.Reaction(k - 1)) += half * up.transpose() + OffsetAt(m, k - 1) * ua.transpose();
    if (k < n) a.block<1, 2>(row + 2, lay.Reaction(k)) += -half * up.transpose() + OffsetAt(m, k) * ua.transpose();
  }
  return a;
}

Eigen::VectorXd EquilibriumRhs(const CaterpillarModel& m, const Eigen::Matrix2Xd& acceleration,
                               const Eigen::VectorXd& angular_acceleration) {
  const int n = m.LinkCount();
  Eigen::VectorXd b(3 * n);
  for (int k = 0; k < n; ++k) {
    const Link& l = m.links[static_cast<std::size_t>(k)];
    b(3 * k) = l.mass * acceleration(0, k);
    b(3 * k + 1) = l.mass * (acceleration(1, k) + m.gravity);
    b(3 * k + 2) = l.inertia * angular_acceleration(k);
  }
  return b;
}

Eigen::Vector2d BoundaryForce(const CaterpillarModel& m, const Eigen::Vector2d& total_reaction,
                              const Eigen::Matrix2Xd& acceleration) {
  Eigen::Vector2d f = total_reaction;
  for (int k = 0; k < m.LinkCount(); ++k) {
    const double mass = m.links[static_cast<std::size_t>(k)].mass;
    f -= mass * (acceleration.col(k) + Eigen::Vector2d(0, m.gravity));
  }
  return f;
}

IdFrame SolveIdFrame(const CaterpillarModel& m, const IdFrameInput& in, const IdOptions& o) {
  const int n = m.LinkCount();
  const UnknownLayout lay{n};
  const Eigen::VectorXd uscale = UnknownScale(m), rscale = RowScale(m);
  // Fixed unknowns (eq. 14's equalities): swing and proleg-free reactions, T_n, F_n.
  Eigen::VectorXd fixed_value = Eigen::VectorXd::Zero(lay.Size());
  std::vector<bool> fixed(static_cast<std::size_t>(lay.Size()), false);
  auto fix = [&](int idx, double v) {
    fixed[static_cast<std::size_t>(idx)] = true;
    fixed_value(idx) = v;
  };
  std::vector<bool> reaction(static_cast<std::size_t>(lay.Size()), false);
  for (int j = 0; j < n; ++j) {
    const int p = ProlegAt(m, j);
    reaction[static_cast<std::size_t>(lay.Reaction(j))] = reaction[static_cast<std::size_t>(lay.Reaction(j) + 1)] = true;
    if (p < 0 || !in.stance[static_cast<std::size_t>(p)]) {
      fix(lay.Reaction(j), 0);
      fix(lay.Reaction(j) + 1, 0);
    }
  }
  if (in.boundary_given) {
    fix(lay.Force(n), in.boundary_force.x());
    fix(lay.Force(n) + 1, in.boundary_force.y());
  }
  fix(lay.Torque(n), 0);
  std::vector<int> free;
  std::vector<int> column(static_cast<std::size_t>(lay.Size()), -1);
  for (int i = 0; i < lay.Size(); ++i) {
    if (!fixed[static_cast<std::size_t>(i)]) {
      column[static_cast<std::size_t>(i)] = static_cast<int>(free.size());
      free.push_back(i);
    }
  }
  const auto nf = static_cast<Eigen::Index>(free.size());
  // Scaled equilibrium rows: W diag(1/rscale) (A diag(uscale) v - b + A_fixed u_fixed).
  const Eigen::MatrixXd a = rscale.cwiseInverse().asDiagonal() * EquilibriumMatrix(m, in.pose);
  const Eigen::VectorXd b = rscale.cwiseInverse().asDiagonal() *
                            EquilibriumRhs(m, in.acceleration, in.angular_acceleration);
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(3 * n + nf, nf);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n + nf);
  f.head(3 * n) = o.equilibrium_weight * (b - a * fixed_value);
  for (Eigen::Index c = 0; c < nf; ++c) {
    const int i = free[static_cast<std::size_t>(c)];
    e.col(c).head(3 * n) = o.equilibrium_weight * a.col(i) * uscale(i);
    const double w = reaction[static_cast<std::size_t>(i)] ? 1.0 : o.internal_weight;
    e(3 * n + c, c) = w;
    f(3 * n + c) = in.prior.size() > 0 ? w * in.prior(i) / uscale(i) : 0.0;
  }
  // Inequalities (eq. 14's G_2) on scaled free unknowns.
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> rhs;
  for (int j = 0; j < n; ++j) {
    const int c = column[static_cast<std::size_t>(lay.Reaction(j) + 1)];
    if (c < 0) continue;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(nf);
    g(c) = 1;  // vertical reaction >= 0: prolegs push, never pull
    rows.push_back(g);
    rhs.push_back(0);
  }
  if (o.compression != CompressionRule::kNone) {
    for (int k = 1; k <= n; ++k) {
      if (LinkSupported(m, in.stance, k, o.compression)) continue;
      const Eigen::Vector2d ua = AxialUnit(in.pose.angles(k - 1));
      for (int joint : {k - 1, k}) {
        if (joint < 1 || joint >= n) continue;  // F_0 = 0 and F_n is given
        if (!GrippedOnBothSides(m, in.stance, joint)) continue;
        Eigen::VectorXd g = Eigen::VectorXd::Zero(nf);
        g(column[static_cast<std::size_t>(lay.Force(joint))]) = ua.x();
        g(column[static_cast<std::size_t>(lay.Force(joint) + 1)]) = ua.y();
        rows.push_back(g);
        rhs.push_back(o.compression_min / m.BodyWeight());
      }
    }
  }
  Eigen::MatrixXd g(static_cast<Eigen::Index>(rows.size()), nf);
  Eigen::VectorXd h(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    g.row(static_cast<Eigen::Index>(r)) = rows[r].transpose();
    h(static_cast<Eigen::Index>(r)) = rhs[r];
  }
  const LsiResult sol = InequalityLeastSquares(e, f, g, h);
  IdFrame out;
  out.status = sol.status;
  out.active = sol.active;
  out.u = fixed_value;
  if (sol.status != SolveStatus::kConverged) {
    out.u.setConstant(std::numeric_limits<double>::quiet_NaN());
    out.residual = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  for (Eigen::Index c = 0; c < nf; ++c) {
    const int i = free[static_cast<std::size_t>(c)];
    out.u(i) = sol.x(c) * uscale(i);
  }
  out.residual = (a * out.u - b).norm();
  return out;
}

Eigen::Vector2d ProlegReaction(const CaterpillarModel& m, const Eigen::VectorXd& u, int proleg) {
  const int joint = m.prolegs[static_cast<std::size_t>(proleg)].joint;
  const UnknownLayout lay{m.LinkCount()};
  const Eigen::Vector2d r = u.segment<2>(lay.Reaction(joint));
  return joint == 0 ? r : Eigen::Vector2d(2 * r);
}

Eigen::Vector2d AxialShear(const Pose& pose, const Eigen::VectorXd& u, const UnknownLayout& layout, int joint) {
  const Eigen::Vector2d f = u.segment<2>(layout.Force(joint));
  const double th = pose.angles(joint - 1);
  return {AxialUnit(th).dot(f), PerpUnit(th).dot(f)};
}

double TraceCorrelation(const Eigen::VectorXd& s, const Eigen::VectorXd& m) {
  const double ss = s.squaredNorm(), mm = m.squaredNorm();
  if (!(ss > 0) || !(mm > 0)) return std::numeric_limits<double>::quiet_NaN();
  return s.dot(m) / std::sqrt(ss * mm);
}

}  // namespace modeshaper::caterpillar
