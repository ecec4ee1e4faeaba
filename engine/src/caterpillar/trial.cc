#include "modeshaper/caterpillar/trial.h"

#include <cmath>

#include "caterpillar/differentiate.h"

namespace modeshaper::caterpillar {
namespace {

bool InSwing(const std::vector<SwingInterval>& swings, double phase) {
  for (const SwingInterval& s : swings) {
    const double len = s.end - s.start;
    const double offset = phase - s.start - std::floor(phase - s.start);  // in [0, 1)
    if (offset < len) return true;
  }
  return false;
}

}  // namespace

std::vector<std::vector<bool>> StanceFromTemplate(const ContactTemplate& c, const Eigen::VectorXd& times) {
  std::vector<std::vector<bool>> out(static_cast<std::size_t>(times.size()));
  for (Eigen::Index f = 0; f < times.size(); ++f) {
    double phase = c.phase_at_first_frame + (times(f) - times(0)) / c.period;
    phase -= std::floor(phase);
    for (const auto& swings : c.swing) out[static_cast<std::size_t>(f)].push_back(!InSwing(swings, phase));
  }
  return out;
}

int FirstAirborneFrame(const std::vector<std::vector<bool>>& stance) {
  for (std::size_t f = 0; f < stance.size(); ++f) {
    bool any = false;
    for (bool s : stance[f]) any = any || s;
    if (!any) return static_cast<int>(f);
  }
  return -1;
}

Kinematics KinematicsOf(const CaterpillarModel& m, const Trial& t, const std::vector<IkFrame>& ik,
                        const SmoothingOptions& s, bool with_inertia) {
  const int n = m.LinkCount();
  const auto frames = static_cast<Eigen::Index>(ik.size());
  Kinematics k;
  Eigen::MatrixXd centres(frames, 2 * n), angles(frames, n);
  for (Eigen::Index f = 0; f < frames; ++f) {
    k.poses.push_back(PoseOf(m, ik[static_cast<std::size_t>(f)].z));
    const Pose& p = k.poses.back();
    for (int l = 0; l < n; ++l) {
      centres(f, 2 * l) = p.centres(0, l);
      centres(f, 2 * l + 1) = p.centres(1, l);
    }
    angles.row(f) = p.angles.transpose();
  }
  if (!with_inertia) {
    k.acceleration = Eigen::MatrixXd::Zero(frames, 2 * n);
    k.angular_acceleration = Eigen::MatrixXd::Zero(frames, n);
    return k;
  }
  const double dt = 1.0 / t.sample_rate;
  k.acceleration = SmoothedSecondDerivative(centres, dt, s.window, s.order);
  k.angular_acceleration = SmoothedSecondDerivative(angles, dt, s.window, s.order);
  return k;
}

DynamicsSeries SolveDynamics(const CaterpillarModel& m, const Trial& t, const Kinematics& k, const IdOptions& o,
                             const std::function<bool(int)>& keep_going) {
  const int n = m.LinkCount();
  const auto np = static_cast<Eigen::Index>(m.prolegs.size());
  const auto frames = static_cast<Eigen::Index>(k.poses.size());
  const UnknownLayout lay{n};
  const double bw = m.BodyWeight();
  DynamicsSeries out;
  out.mode = o.mode;
  out.reactions.setZero(frames, 2 * np);
  out.axial.setZero(frames, n);
  out.shear.setZero(frames, n);
  out.torque.setZero(frames, n);
  out.boundary.setZero(frames, 4);
  for (Eigen::Index f = 0; f < frames; ++f) {
    if (keep_going && !keep_going(static_cast<int>(f))) break;
    IdFrameInput in;
    in.pose = k.poses[static_cast<std::size_t>(f)];
    in.acceleration = Eigen::Map<const Eigen::Matrix2Xd>(Eigen::VectorXd(k.acceleration.row(f).transpose()).data(), 2, n);
    in.angular_acceleration = k.angular_acceleration.row(f).transpose();
    in.stance = t.stance[static_cast<std::size_t>(f)];
    Eigen::Vector2d total = Eigen::Vector2d::Zero();
    for (Eigen::Index p = 0; p < np; ++p) total += t.reactions.row(f).segment<2>(2 * p).transpose();
    in.boundary_force = BoundaryForce(m, total, in.acceleration);
    Eigen::Vector2d inertial = Eigen::Vector2d::Zero();
    for (int l = 0; l < n; ++l) {
      const Eigen::Vector2d fl = m.links[static_cast<std::size_t>(l)].mass * in.acceleration.col(l);
      inertial += fl;
      out.max_link_inertial = std::max(out.max_link_inertial, fl.norm() / bw);
    }
    out.max_inertial_x = std::max(out.max_inertial_x, std::abs(inertial.x()) / bw);
    out.max_inertial_y = std::max(out.max_inertial_y, std::abs(inertial.y()) / bw);
    out.frames.push_back(SolveIdFrame(m, in, o));
    const IdFrame& r = out.frames.back();
    if (std::isfinite(r.residual)) out.max_residual = std::max(out.max_residual, r.residual);
    for (Eigen::Index p = 0; p < np; ++p) {
      out.reactions.row(f).segment<2>(2 * p) = ProlegReaction(m, r.u, static_cast<int>(p)).transpose();
    }
    for (int j = 1; j <= n; ++j) {
      const Eigen::Vector2d as = AxialShear(in.pose, r.u, lay, j);
      out.axial(f, j - 1) = as.x();
      out.shear(f, j - 1) = as.y();
      out.torque(f, j - 1) = r.u(lay.Torque(j));
    }
    out.boundary.row(f) << r.u(lay.Force(n)), r.u(lay.Force(n) + 1), out.axial(f, n - 1), out.shear(f, n - 1);
  }
  out.correlation.resize(np, 2);
  const Eigen::Index done = static_cast<Eigen::Index>(out.frames.size());
  for (Eigen::Index p = 0; p < np; ++p) {
    for (int c = 0; c < 2; ++c) {
      out.correlation(p, c) = TraceCorrelation(out.reactions.col(2 * p + c).head(done),
                                               t.reactions.col(2 * p + c).head(done));
    }
  }
  return out;
}

}  // namespace modeshaper::caterpillar
