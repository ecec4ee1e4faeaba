#include "modeshaper/caterpillar/inverse_kinematics.h"

#include <cmath>

#include "caterpillar/lsi.h"

namespace modeshaper::caterpillar {
namespace {

double MeanLength(const CaterpillarModel& m) {
  double s = 0;
  for (const Link& l : m.links) s += l.length;
  return s / m.LinkCount();
}

// Angles are scaled by the mean link length so that every variable is in metres.
Eigen::VectorXd VariableScale(const CaterpillarModel& m) {
  Eigen::VectorXd s = Eigen::VectorXd::Ones(m.ConfigurationSize());
  const double len = MeanLength(m);
  for (int k = 1; k <= m.LinkCount(); ++k) s(2 * k + 1) = len;
  return s;
}

// Linearised constraints G dz >= h at z.
void Constraints(const CaterpillarModel& m, const Eigen::VectorXd& z, const IkOptions& o, Eigen::MatrixXd* g,
                 Eigen::VectorXd* h) {
  const int n = m.LinkCount();
  const int ground_rows = o.ground_constraint ? n + 1 : 0;
  g->setZero(ground_rows + n, z.size());
  h->resize(ground_rows + n);
  if (o.ground_constraint) {
    g->topRows(ground_rows) = JointHeightJacobian(m, z);
    const Pose pose = PoseOf(m, z);
    for (int k = 0; k <= n; ++k) (*h)(k) = m.ground_height - pose.joints(1, k);
  }
  for (int k = 1; k <= n; ++k) {
    (*g)(ground_rows + k - 1, 2 * k) = 1;
    (*h)(ground_rows + k - 1) = o.min_length_fraction * m.links[static_cast<std::size_t>(k - 1)].length - z(2 * k);
  }
}

// Lifts the whole chain (y_1 moves every joint alike) until no joint is below the ground, so
// every iterate satisfies eq. 8 exactly. The linearised constraints of a step hold only to first
// order; without this a step could end below the ground, every later step that restored the
// constraint raised the marker cost and was rejected, and the frame "converged" infeasible.
void LiftAboveGround(const CaterpillarModel& m, const IkOptions& o, Eigen::VectorXd* z) {
  if (!o.ground_constraint) return;
  const double lowest = PoseOf(m, *z).joints.row(1).minCoeff();
  if (lowest < m.ground_height) (*z)(1) += m.ground_height - lowest;
}

}  // namespace

Eigen::VectorXd InitialGuess(const CaterpillarModel& m, const Eigen::VectorXd& markers) {
  const int n = m.LinkCount();
  Eigen::Vector2d first = Eigen::Vector2d::Zero(), last = Eigen::Vector2d::Zero();
  int nf = 0, nl = 0;
  for (std::size_t j = 0; j < m.markers.size(); ++j) {
    const Eigen::Vector2d t = markers.segment<2>(2 * static_cast<Eigen::Index>(j));
    if (m.markers[j].link == m.markers.front().link) first += t, ++nf;
    if (m.markers[j].link == m.markers.back().link) last += t, ++nl;
  }
  first /= nf;
  last /= nl;
  const Eigen::Vector2d d = last - first;
  const double theta = d.norm() > 0 ? std::atan2(d.y(), d.x()) : 0.0;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(m.ConfigurationSize());
  for (int k = 1; k <= n; ++k) {
    z(2 * k) = m.links[static_cast<std::size_t>(k - 1)].length;
    z(2 * k + 1) = theta;
  }
  // Shift the chain so that the mean model marker matches the mean measured marker.
  const Eigen::VectorXd t = MarkerPositions(m, z);
  const auto count = static_cast<double>(m.markers.size());
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  for (std::size_t j = 0; j < m.markers.size(); ++j) {
    shift += (markers.segment<2>(2 * static_cast<Eigen::Index>(j)) - t.segment<2>(2 * static_cast<Eigen::Index>(j))) / count;
  }
  z(0) = shift.x();
  z(1) = std::max(shift.y(), m.ground_height + 0.5 * m.links.front().length * std::abs(std::sin(theta)));
  return z;
}

IkFrame SolveFrame(const CaterpillarModel& m, const Eigen::VectorXd& markers, const Eigen::VectorXd& start,
                   const IkOptions& o) {
  const Eigen::VectorXd scale = VariableScale(m);
  const auto nz = static_cast<Eigen::Index>(start.size());
  IkFrame out;
  out.z = start;
  LiftAboveGround(m, o, &out.z);
  Eigen::VectorXd r = markers - MarkerPositions(m, out.z);
  double cost = r.squaredNorm();
  double mu = 1e-6;
  out.status = SolveStatus::kIterationLimit;
  Eigen::MatrixXd g;
  Eigen::VectorXd h;
  for (out.iterations = 0; out.iterations < o.max_iterations; ++out.iterations) {
    // In scaled variables s = dz .* scale: min ||J S^-1 s - r||^2 + mu ||s||^2, G S^-1 s >= h.
    const Eigen::MatrixXd js = MarkerJacobian(m, out.z) * scale.cwiseInverse().asDiagonal();
    Constraints(m, out.z, o, &g, &h);
    const Eigen::MatrixXd gs = g * scale.cwiseInverse().asDiagonal();
    bool accepted = false;
    double step_norm = 0;
    for (int tries = 0; tries < 30 && !accepted; ++tries) {
      Eigen::MatrixXd e(js.rows() + nz, nz);
      e << js, std::sqrt(mu) * Eigen::MatrixXd::Identity(nz, nz);
      Eigen::VectorXd f = Eigen::VectorXd::Zero(js.rows() + nz);
      f.head(js.rows()) = r;
      const LsiResult step = InequalityLeastSquares(e, f, gs, h);
      if (step.status != SolveStatus::kConverged) {
        mu *= 10;
        continue;
      }
      const Eigen::VectorXd dz = step.x.cwiseQuotient(scale);
      Eigen::VectorXd trial = out.z + dz;
      LiftAboveGround(m, o, &trial);
      const Eigen::VectorXd rt = markers - MarkerPositions(m, trial);
      const double ct = rt.squaredNorm();
      if (ct <= cost) {
        step_norm = step.x.norm();
        out.z = trial;
        r = rt;
        const double prev = cost;
        cost = ct;
        accepted = true;
        mu = std::max(mu / 5, 1e-12);
        if (prev - ct <= 1e-16 * prev) step_norm = 0;
      } else {
        mu *= 4;
      }
    }
    if (!accepted || step_norm <= o.step_tolerance * (1 + out.z.cwiseProduct(scale).norm())) {
      out.status = SolveStatus::kConverged;
      ++out.iterations;
      break;
    }
  }
  if (!out.z.allFinite()) out.status = SolveStatus::kDiverged;
  const auto markers_n = static_cast<double>(m.markers.size());
  out.rms_residual = std::sqrt(cost / markers_n);
  for (Eigen::Index j = 0; j < r.size() / 2; ++j) out.max_residual = std::max(out.max_residual, r.segment<2>(2 * j).norm());
  const Pose pose = PoseOf(m, out.z);
  for (int k = 0; k <= m.LinkCount(); ++k) out.active_ground += pose.joints(1, k) - m.ground_height < 1e-9 ? 1 : 0;
  return out;
}

std::vector<IkFrame> SolveTrial(const CaterpillarModel& m, const Eigen::MatrixXd& tracks, const IkOptions& o,
                                const std::function<bool(int)>& keep_going) {
  std::vector<IkFrame> frames;
  frames.reserve(static_cast<std::size_t>(tracks.rows()));
  Eigen::VectorXd start;
  for (Eigen::Index f = 0; f < tracks.rows(); ++f) {
    if (keep_going && !keep_going(static_cast<int>(f))) break;
    const Eigen::VectorXd t = tracks.row(f).transpose();
    if (f == 0) start = InitialGuess(m, t);
    frames.push_back(SolveFrame(m, t, start, o));
    start = frames.back().z;
  }
  return frames;
}

int MarkerRank(const CaterpillarModel& m, const Eigen::VectorXd& z) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(MarkerJacobian(m, z) * VariableScale(m).cwiseInverse().asDiagonal());
  qr.setThreshold(1e-9);
  return static_cast<int>(qr.rank());
}

}  // namespace modeshaper::caterpillar
