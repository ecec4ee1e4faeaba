#include "modeshaper/caterpillar/synthetic.h"

#include <cmath>
#include <random>

namespace modeshaper::caterpillar {
namespace {

// Minimum-jerk ramp 0 -> 1 and a C2 bump with peak 1 at s = 1/2, with derivatives in s.
struct Profile {
  double value, d1, d2;
};
Profile Ramp(double s) {
  return {s * s * s * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) * (1 - s), 60 * s * (1 - s) * (1 - 2 * s)};
}
Profile Bump(double s) {
  const double a = s * (1 - s);
  return {64 * a * a * a, 192 * a * a * (1 - 2 * s), 384 * a * ((1 - 2 * s) * (1 - 2 * s) - a)};
}

struct JointMotion {
  Eigen::Vector2d p, v, a;
};

JointMotion MotionOf(const CrawlOptions& o, double rest_x, double onset, double t) {
  const double tau = o.start_phase + t / o.period - onset;
  const double cycles = std::floor(tau), phase = tau - cycles;
  JointMotion j{{rest_x + o.step_length * cycles, o.body_height}, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  if (phase >= o.swing_fraction) {
    j.p.x() += o.step_length;
    return j;
  }
  const double s = phase / o.swing_fraction, ds = 1.0 / (o.swing_fraction * o.period);
  const Profile r = Ramp(s), b = Bump(s);
  j.p += Eigen::Vector2d(o.step_length * r.value, o.lift_height * b.value);
  j.v = Eigen::Vector2d(o.step_length * r.d1, o.lift_height * b.d1) * ds;
  j.a = Eigen::Vector2d(o.step_length * r.d2, o.lift_height * b.d2) * ds * ds;
  return j;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// The generator's prior: link weights (plus vertical inertia) to the nearest gripping proleg,
// and a tension pair between the outermost ones.
Eigen::VectorXd Prior(const CaterpillarModel& m, const std::vector<bool>& stance, const Eigen::Matrix2Xd& acc,
                      double self_stress) {
  const UnknownLayout lay{m.LinkCount()};
  Eigen::VectorXd u = Eigen::VectorXd::Zero(lay.Size());
  std::vector<int> grip;
  for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
    if (stance[p]) grip.push_back(static_cast<int>(p));
  }
  if (grip.empty()) return u;
  auto add = [&](int p, const Eigen::Vector2d& total) {
    const int joint = m.prolegs[static_cast<std::size_t>(p)].joint;
    u.segment<2>(lay.Reaction(joint)) += joint == 0 ? total : Eigen::Vector2d(total / 2);
  };
  for (int l = 0; l < m.LinkCount(); ++l) {
    const double centre = l + 0.5;  // in joint units
    double best = 1e300;
    for (int p : grip) best = std::min(best, std::abs(m.prolegs[static_cast<std::size_t>(p)].joint - centre));
    std::vector<int> nearest;
    for (int p : grip) {
      if (std::abs(m.prolegs[static_cast<std::size_t>(p)].joint - centre) <= best + 1e-9) nearest.push_back(p);
    }
    const double load = m.links[static_cast<std::size_t>(l)].mass * (m.gravity + acc(1, l));
    for (int p : nearest) add(p, Eigen::Vector2d(0, load / static_cast<double>(nearest.size())));
  }
  if (grip.size() >= 2 && self_stress != 0) {
    const double pull = self_stress * m.BodyWeight();
    add(grip.front(), Eigen::Vector2d(-pull, 0));
    add(grip.back(), Eigen::Vector2d(pull, 0));
  }
  return u;
}

}  // namespace

Crawl GenerateCrawl(const CaterpillarModel& m, const CrawlOptions& o, const IdOptions& rules) {
  const int n = m.LinkCount();
  const auto np = static_cast<Eigen::Index>(m.prolegs.size());
  const auto frames = static_cast<Eigen::Index>(o.frames);
  Crawl c;
  Trial& t = c.trial;
  t.sample_rate = o.sample_rate;
  t.times = Eigen::VectorXd::LinSpaced(frames, 0.0, static_cast<double>(frames - 1) / o.sample_rate);
  // Contact template of the prolegs (their joints' swing phases).
  c.contacts.period = o.period;
  c.contacts.phase_at_first_frame = o.start_phase;
  for (const Proleg& p : m.prolegs) {
    const double onset = o.wave_span * p.joint / n;
    c.contacts.swing.push_back({{onset, onset + o.swing_fraction}});
  }
  t.stance = StanceFromTemplate(c.contacts, t.times);
  std::vector<double> rest(static_cast<std::size_t>(n + 1), 0.0);
  for (int k = 1; k <= n; ++k) rest[static_cast<std::size_t>(k)] = rest[static_cast<std::size_t>(k - 1)] + m.links[static_cast<std::size_t>(k - 1)].length;

  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto nm = static_cast<Eigen::Index>(m.markers.size());
  c.configurations.resize(frames, m.ConfigurationSize());
  t.markers.resize(frames, 2 * nm);
  t.reactions.setZero(frames, 2 * np);
  c.true_reactions.setZero(frames, 2 * np);
  c.kinematics.acceleration.resize(frames, 2 * n);
  c.kinematics.angular_acceleration.resize(frames, n);
  IdOptions generator = rules;
  generator.mode = DynamicsMode::kDynamic;
  for (Eigen::Index f = 0; f < frames; ++f) {
    std::vector<JointMotion> joints;
    Eigen::Matrix2Xd p(2, n + 1);
    for (int k = 0; k <= n; ++k) {
      joints.push_back(MotionOf(o, rest[static_cast<std::size_t>(k)], o.wave_span * k / n, t.times(f)));
      p.col(k) = joints.back().p;
    }
    const Eigen::VectorXd z = ConfigurationFromJoints(p);
    c.configurations.row(f) = z.transpose();
    IdFrameInput in;
    in.pose = PoseOf(m, z);
    in.acceleration.resize(2, n);
    in.angular_acceleration.resize(n);
    for (int k = 1; k <= n; ++k) {
      const JointMotion &a = joints[static_cast<std::size_t>(k - 1)], &b = joints[static_cast<std::size_t>(k)];
      in.acceleration.col(k - 1) = 0.5 * (a.a + b.a);
      const Eigen::Vector2d d = b.p - a.p, dv = b.v - a.v, da = b.a - a.a;
      const double d2 = d.squaredNorm();
      in.angular_acceleration(k - 1) = Cross(d, da) / d2 - 2 * d.dot(dv) * Cross(d, dv) / (d2 * d2);
      c.kinematics.acceleration.block<1, 2>(f, 2 * (k - 1)) = in.acceleration.col(k - 1).transpose();
    }
    c.kinematics.angular_acceleration.row(f) = in.angular_acceleration.transpose();
    c.kinematics.poses.push_back(in.pose);
    in.stance = t.stance[static_cast<std::size_t>(f)];
    in.boundary_given = false;
    in.prior = Prior(m, in.stance, in.acceleration, o.self_stress);
    IdFrame sol = SolveIdFrame(m, in, generator);
    if (sol.active > 0) ++c.active_constraint_frames;
    c.forces.push_back(sol.u);
    for (Eigen::Index q = 0; q < np; ++q) {
      const Eigen::Vector2d r = ProlegReaction(m, sol.u, static_cast<int>(q));
      c.true_reactions.block<1, 2>(f, 2 * q) = r.transpose();
      Eigen::Vector2d measured = r;
      if (in.stance[static_cast<std::size_t>(q)] && o.force_noise > 0) {
        measured += o.force_noise * m.BodyWeight() * Eigen::Vector2d(normal(rng), normal(rng));
      }
      t.reactions.block<1, 2>(f, 2 * q) = measured.transpose();
    }
    Eigen::VectorXd marks = MarkerPositions(m, z);
    for (Eigen::Index i = 0; i < marks.size(); ++i) marks(i) += o.marker_noise * normal(rng);
    t.markers.row(f) = marks.transpose();
  }
  return c;
}

}  // namespace modeshaper::caterpillar
