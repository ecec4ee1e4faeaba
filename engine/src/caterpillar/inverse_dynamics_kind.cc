// The `inverse_dynamics` job kind (chapter II): JSON <-> trial, inverse kinematics, inverse
// dynamics and the figures of Figures 11-14 and eq. 16.
#include <cmath>
#include <map>

#include "caterpillar/trial_json.h"
#include "core/kinds.h"

namespace modeshaper::internal {
namespace {

using namespace caterpillar;

Json NumberOrNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json Column(const Eigen::MatrixXd& m, Eigen::Index c) {
  Json out = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.push_back(m(r, c));
  return out;
}

double MeanFinite(const Eigen::VectorXd& v) {
  double s = 0;
  int k = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v(i))) s += v(i), ++k;
  }
  return k ? s / k : std::numeric_limits<double>::quiet_NaN();
}

Json ModelJson(const CaterpillarModel& m) {
  Json legs = Json::array();
  for (const Proleg& p : m.prolegs) legs.push_back({{"name", p.name}, {"joint", p.joint}, {"offset", p.offset}});
  return {{"links", m.LinkCount()}, {"configuration_variables", m.ConfigurationSize()},
          {"unknowns", m.UnknownCount()}, {"markers", m.markers.size()}, {"body_weight", m.BodyWeight()},
          {"prolegs", legs}};
}

Json IkJson(const CaterpillarModel& m, const std::vector<IkFrame>& ik, bool series) {
  std::map<std::string, int> counts;
  double max_rms = 0, sum_rms = 0, max_res = 0;
  int max_iter = 0, ground = 0;
  double sum_iter = 0;
  Eigen::MatrixXd z(static_cast<Eigen::Index>(ik.size()), m.ConfigurationSize());
  Json rms = Json::array(), worst = Json::array(), iters = Json::array(), status = Json::array();
  for (std::size_t f = 0; f < ik.size(); ++f) {
    const IkFrame& k = ik[f];
    ++counts[std::string(ToString(k.status))];
    max_rms = std::max(max_rms, k.rms_residual);
    sum_rms += k.rms_residual;
    max_res = std::max(max_res, k.max_residual);
    max_iter = std::max(max_iter, k.iterations);
    sum_iter += k.iterations;
    ground += k.active_ground > 0 ? 1 : 0;
    z.row(static_cast<Eigen::Index>(f)) = k.z.transpose();
    rms.push_back(k.rms_residual);
    worst.push_back(k.max_residual);
    iters.push_back(k.iterations);
    status.push_back(std::string(ToString(k.status)));
  }
  const double nf = static_cast<double>(std::max<std::size_t>(1, ik.size()));
  Json out = {{"solver", "bounded Levenberg-Marquardt, LSI steps (Lawson-Hanson), warm-started"},
              {"status_counts", counts},
              {"rms_residual", {{"max", max_rms}, {"mean", sum_rms / nf}}},
              {"max_marker_residual", max_res},
              {"iterations", {{"max", max_iter}, {"mean", sum_iter / nf}}},
              {"frames_touching_ground", ground},
              {"variables", "x1, y1, L1, theta1, L2, theta2, ..., Ln, thetan"}};
  if (series) {
    out["configurations"] = ToJson(z);
    out["per_frame"] = {{"status", status}, {"rms_residual", rms}, {"max_marker_residual", worst}, {"iterations", iters}};
  }
  return out;
}

Json DynamicsJson(const CaterpillarModel& m, const Trial& t, const DynamicsSeries& d, bool series) {
  std::map<std::string, int> counts;
  for (const IdFrame& f : d.frames) ++counts[std::string(ToString(f.status))];
  const double bw = m.BodyWeight();
  Json corr = Json::array(), reactions = Json::array();
  double max_x = 0, max_y = 0;
  for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
    const auto c = static_cast<Eigen::Index>(p);
    corr.push_back({{"name", m.prolegs[p].name}, {"joint", m.prolegs[p].joint},
                    {"x", NumberOrNull(d.correlation(c, 0))}, {"y", NumberOrNull(d.correlation(c, 1))}});
    max_x = std::max(max_x, d.reactions.col(2 * c).cwiseAbs().maxCoeff() / bw);
    max_y = std::max(max_y, d.reactions.col(2 * c + 1).cwiseAbs().maxCoeff() / bw);
    if (series) {
      reactions.push_back({{"name", m.prolegs[p].name}, {"joint", m.prolegs[p].joint},
                           {"x", Column(d.reactions, 2 * c)}, {"y", Column(d.reactions, 2 * c + 1)},
                           {"measured_x", Column(t.reactions, 2 * c)}, {"measured_y", Column(t.reactions, 2 * c + 1)}});
    }
  }
  Json out = {{"mode", d.mode == DynamicsMode::kDynamic ? "dynamic" : "quasi_static"},
              {"status_counts", counts},
              {"max_equilibrium_residual", d.max_residual},
              {"correlation", corr},
              {"mean_correlation", {{"x", NumberOrNull(MeanFinite(d.correlation.col(0)))},
                                    {"y", NumberOrNull(MeanFinite(d.correlation.col(1)))}}},
              {"max_reaction_fraction", {{"x", max_x}, {"y", max_y}}},
              {"inertial_fraction", {{"total_x", d.max_inertial_x}, {"total_y", d.max_inertial_y},
                                     {"largest_link", d.max_link_inertial}}}};
  if (series) {
    Json status = Json::array(), residual = Json::array(), active = Json::array();
    for (const IdFrame& f : d.frames) {
      status.push_back(std::string(ToString(f.status)));
      residual.push_back(NumberOrNull(f.residual));
      active.push_back(f.active);
    }
    out["per_frame"] = {{"status", status}, {"equilibrium_residual", residual}, {"active_constraints", active}};
    out["ground_reactions"] = reactions;
    out["internal"] = {{"axial", ToJson(d.axial)}, {"shear", ToJson(d.shear)}, {"torque", ToJson(d.torque)},
                       {"note", "rows = frames, columns = joints 1..n; axial > 0 is compression"}};
    out["thoracic_force"] = {{"x", Column(d.boundary, 0)}, {"y", Column(d.boundary, 1)},
                             {"axial", Column(d.boundary, 2)}, {"shear", Column(d.boundary, 3)}};
  }
  return out;
}

double PercentChange(double from, double to) { return 100.0 * (to - from) / std::abs(from); }

Json ComparisonJson(const DynamicsSeries& qs, const DynamicsSeries& dy) {
  const double qx = MeanFinite(qs.correlation.col(0)), qy = MeanFinite(qs.correlation.col(1));
  const double dx = MeanFinite(dy.correlation.col(0)), dyy = MeanFinite(dy.correlation.col(1));
  return {{"correlation_change_percent", {{"x", NumberOrNull(PercentChange(qx, dx))}, {"y", NumberOrNull(PercentChange(qy, dyy))}}},
          {"max_inertial_fraction", {{"x", dy.max_inertial_x}, {"y", dy.max_inertial_y}}},
          {"max_reaction_difference_fraction", (qs.reactions - dy.reactions).cwiseAbs().maxCoeff()}};
}

// How well the analysis recovered the generator's truth.
Json TruthJson(const CaterpillarModel& m, const Crawl& c, const std::vector<IkFrame>& ik,
               const std::vector<const DynamicsSeries*>& series) {
  double joint = 0, length = 0, angle = 0, joint_sq = 0;
  for (std::size_t f = 0; f < ik.size(); ++f) {
    const Pose est = PoseOf(m, ik[f].z);
    const Pose& truth = c.kinematics.poses[f];
    joint = std::max(joint, (est.joints - truth.joints).colwise().norm().maxCoeff());
    joint_sq += (est.joints - truth.joints).squaredNorm();
    length = std::max(length, (est.lengths - truth.lengths).cwiseAbs().maxCoeff());
    angle = std::max(angle, (est.angles - truth.angles).cwiseAbs().maxCoeff());
  }
  Json modes = Json::array();
  for (const DynamicsSeries* d : series) {
    Eigen::MatrixXd rho(static_cast<Eigen::Index>(m.prolegs.size()), 2);
    for (Eigen::Index p = 0; p < rho.rows(); ++p) {
      for (int k = 0; k < 2; ++k) rho(p, k) = TraceCorrelation(d->reactions.col(2 * p + k), c.true_reactions.col(2 * p + k));
    }
    modes.push_back({{"mode", d->mode == DynamicsMode::kDynamic ? "dynamic" : "quasi_static"},
                     {"min_correlation_to_truth", {{"x", rho.col(0).minCoeff()}, {"y", rho.col(1).minCoeff()}}},
                     {"max_reaction_error_fraction", (d->reactions - c.true_reactions).cwiseAbs().maxCoeff() / m.BodyWeight()}});
  }
  const double joint_rms = std::sqrt(joint_sq / std::max(1.0, static_cast<double>(ik.size()) * (m.LinkCount() + 1)));
  return {{"max_joint_error", joint}, {"rms_joint_error", joint_rms}, {"max_length_error", length}, {"max_angle_error", angle},
          {"active_constraint_frames", c.active_constraint_frames}, {"dynamics", modes}};
}

Json Run(const Reader& spec, JobContext& ctx) {
  CaterpillarJob job = ReadCaterpillarJob(spec, ctx.options().seed);
  const CaterpillarModel& m = job.model;
  std::optional<Crawl> crawl;
  if (job.synthetic) {
    ctx.Progress(0.02, "synthetic crawl");
    crawl = GenerateCrawl(m, *job.synthetic, job.analysis.id);
    job.trial = crawl->trial;
  }
  const Trial& t = job.trial;
  const double frames = t.Frames();
  auto keep = [&](double base, double span) {
    return [&ctx, base, span, frames](int f) {
      ctx.CheckStop();
      if (f % 32 == 0) ctx.Progress(base + span * f / frames, "frames");
      return true;
    };
  };
  const std::vector<IkFrame> ik = SolveTrial(m, t.markers, job.analysis.ik, keep(0.05, 0.45));
  std::vector<DynamicsSeries> series;
  auto solve = [&](DynamicsMode mode, double base) {
    IdOptions o = job.analysis.id;
    o.mode = mode;
    const Kinematics k = KinematicsOf(m, t, ik, job.analysis.smoothing, mode == DynamicsMode::kDynamic);
    series.push_back(SolveDynamics(m, t, k, o, keep(base, 0.2)));
  };
  if (job.both_modes) {
    solve(DynamicsMode::kQuasiStatic, 0.5);
    solve(DynamicsMode::kDynamic, 0.7);
  } else {
    solve(job.analysis.id.mode, 0.5);
  }
  Json times = Json::array();
  for (Eigen::Index f = 0; f < t.times.size(); ++f) times.push_back(t.times(f));
  Json out = {{"model", ModelJson(m)}, {"frames", t.Frames()}, {"sample_rate", t.sample_rate},
              {"inverse_kinematics", IkJson(m, ik, job.series)}};
  if (job.series) out["times"] = times;
  Json dyn = Json::array();
  for (const DynamicsSeries& d : series) dyn.push_back(DynamicsJson(m, t, d, job.series));
  out["inverse_dynamics"] = dyn;
  if (job.both_modes) out["quasi_static_test"] = ComparisonJson(series[0], series[1]);
  if (crawl) {
    std::vector<const DynamicsSeries*> ptrs;
    for (const DynamicsSeries& d : series) ptrs.push_back(&d);
    out["synthetic"] = TruthJson(m, *crawl, ik, ptrs);
  }
  return out;
}

}  // namespace

JobKind InverseDynamicsKind() {
  JobKind k;
  k.name = "inverse_dynamics";
  k.summary = "extensible-link chain + marker tracks + contacts -> configurations, internal and ground forces (ch. II)";
  k.validate = [](const Reader& spec) { ReadCaterpillarJob(spec, 1); };
  k.run = Run;
  return k;
}

}  // namespace modeshaper::internal
