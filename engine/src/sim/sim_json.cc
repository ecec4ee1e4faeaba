#include "sim/sim_json.h"

#include <algorithm>
#include <cmath>
#include <vector>
#include <numbers>

namespace modeshaper::sim {
namespace {
constexpr double kHalfPi = std::numbers::pi / 2.0;
}

SinusoidalInput ReadSinusoids(const Reader& r, Eigen::Index inputs) {
  SinusoidalInput u;
  for (std::size_t k = 0; k < r.Size(); ++k) {
    Reader s = r.At(k);
    s.OnlyKeys({"omega", "amplitude", "phase", "harmonic"});
    Sinusoid term;
    term.omega = s.Number("omega");
    if (term.omega < 0) s.At("omega").Fail("must be >= 0");
    Eigen::VectorXd amp = s.At("amplitude").Vector();
    Eigen::VectorXd phase = s.Find("phase") ? s.At("phase").Vector() : Eigen::VectorXd::Zero(amp.size());
    if (amp.size() != inputs) {
      s.At("amplitude").Fail("has " + std::to_string(amp.size()) + " entries, the system has " +
                             std::to_string(inputs) + " inputs");
    }
    if (phase.size() != inputs) {
      s.At("phase").Fail("has " + std::to_string(phase.size()) + " entries, the system has " +
                         std::to_string(inputs) + " inputs");
    }
    term.phasor.resize(inputs);
    for (Eigen::Index i = 0; i < inputs; ++i) term.phasor(i) = std::polar(amp(i), phase(i) - kHalfPi);
    u.push_back(std::move(term));
  }
  return u;
}

Json SinusoidsJson(const SinusoidalInput& u) {
  Json out = Json::array();
  for (const auto& s : u) {
    Json amp = Json::array(), phase = Json::array();
    for (Eigen::Index i = 0; i < s.phasor.size(); ++i) {
      amp.push_back(std::abs(s.phasor(i)));
      phase.push_back(std::remainder(std::arg(s.phasor(i)) + kHalfPi, 2.0 * std::numbers::pi));
    }
    out.push_back({{"omega", s.omega}, {"amplitude", amp}, {"phase", phase}});
  }
  return out;
}

Reference ReadReference(const Reader& r, Eigen::Index states) {
  r.OnlyKeys({"period", "states"});
  Reference ref;
  ref.period = r.Positive("period");
  ref.states = r.At("states").Matrix();
  if (ref.states.rows() != states || ref.states.cols() < 2) {
    r.At("states").Fail("must have N = " + std::to_string(states) + " rows and at least 2 columns");
  }
  return ref;
}

Eigen::VectorXd ReferenceAt(const Reference& ref, double t) {
  const Eigen::Index k = ref.states.cols();
  double s = std::fmod(t, ref.period);
  if (s < 0) s += ref.period;
  const double pos = s / ref.period * double(k);
  const Eigen::Index i = static_cast<Eigen::Index>(std::floor(pos)) % k;
  const double frac = pos - std::floor(pos);
  return (1.0 - frac) * ref.states.col(i) + frac * ref.states.col((i + 1) % k);
}

ResponseOptions ReadResponseOptions(const Reader& spec) {
  ResponseOptions o;
  o.settling_tolerance = spec.Number("settling_tolerance", o.settling_tolerance);
  if (!(o.settling_tolerance > 0 && o.settling_tolerance < 1)) {
    spec.At("settling_tolerance").Fail("must be in (0, 1)");
  }
  o.max_output_samples = spec.IntegerIn("max_output_samples", 2, 1000000, o.max_output_samples);
  return o;
}

namespace {

double PeriodOf(const ResponseOptions& o, const Reference* reference) {
  return o.period > 0 ? o.period : (reference ? reference->period : 0.0);
}

Eigen::Index SamplesOf(double duration, double rate) {
  return static_cast<Eigen::Index>(std::floor(duration * rate + 1e-9)) + 1;
}

Eigen::Index StrideOf(Eigen::Index samples, const ResponseOptions& o) {
  return std::max<Eigen::Index>(1, (samples + o.max_output_samples - 1) / o.max_output_samples);
}

// Position in r.kept of sample index k (which must be kept).
Eigen::Index ColumnOf(const LtiResponse& r, Eigen::Index k) {
  return static_cast<Eigen::Index>(std::lower_bound(r.kept.begin(), r.kept.end(), k) - r.kept.begin());
}

Json FinalPeriodFidelity(const LtiResponse& r, double period, const Reference* reference) {
  const Eigen::Index per = static_cast<Eigen::Index>(std::llround(period / r.dt));
  const Eigen::Index k = r.samples;
  if (per < 2 || per > k) return nullptr;
  const Eigen::Index c0 = ColumnOf(r, k - per);  // the tail is kept whole: columns c0 .. c0 + per - 1
  Json out = {{"window_start", r.times(c0)}, {"window_end", r.times(c0 + per - 1)}};
  Json vs_steady = Json::array(), vs_ref = Json::array();
  for (Eigen::Index i = 0; i < r.states.rows(); ++i) {
    Eigen::VectorXd s = r.states.row(i).segment(c0, per).transpose();
    vs_steady.push_back(Correlation(s, r.steady.row(i).segment(c0, per).transpose()));
    if (reference != nullptr) {
      Eigen::VectorXd m(per);
      for (Eigen::Index j = 0; j < per; ++j) m(j) = ReferenceAt(*reference, r.times(c0 + j))(i);
      m.array() -= m.mean();
      vs_ref.push_back(Correlation(s, m));
    }
  }
  out["correlation_vs_steady_state"] = vs_steady;
  if (reference != nullptr) out["correlation_vs_reference"] = vs_ref;
  // The last period at full rate, for plotting the steady shape (figs. 21, 27).
  Json times = Json::array();
  for (Eigen::Index j = 0; j < per; ++j) times.push_back(r.times(c0 + j));
  out["samples"] = {{"times", times}, {"states", ToJson(Eigen::MatrixXd(r.states.middleCols(c0, per)))}};
  if (reference != nullptr) {
    Eigen::MatrixXd ref(r.states.rows(), per);
    for (Eigen::Index j = 0; j < per; ++j) ref.col(j) = ReferenceAt(*reference, r.times(c0 + j));
    out["samples"]["reference"] = ToJson(ref);
  }
  return out;
}

}  // namespace

Sampling SamplingFor(const ResponseOptions& o, const Reference* reference, double duration, double rate) {
  Sampling s;
  const Eigen::Index samples = SamplesOf(duration, rate);
  s.stride = StrideOf(samples, o);
  s.period = PeriodOf(o, reference);
  s.shape_threshold = o.shape_threshold;
  if (s.period > 0) s.tail = static_cast<Eigen::Index>(std::llround(s.period * rate));
  return s;
}

Json ResponseJson(const LtiResponse& r, const ResponseOptions& o, const Reference* reference) {
  Settling st = AmplitudeSettling(r, o.settling_tolerance);
  Json out;
  out["method"] = "closed-form steady state + matrix-exponential transient";
  out["steady_state_amplitude"] = r.steady_amplitude;
  out["spectral_abscissa"] = r.spectral_abscissa;
  out["settling"] = {{"tolerance", st.tolerance},
                     {"reached", st.reached},
                     {"time", st.reached ? Json(st.time) : Json(nullptr)},
                     {"predicted_time", std::isfinite(st.predicted_time) ? Json(st.predicted_time) : Json(nullptr)}};
  const double period = PeriodOf(o, reference);
  if (period > 0 && r.samples > 1) {
    const double shape = r.shape_computed ? r.shape_time : ShapeSettlingTime(r, period, o.shape_threshold);
    out["settling"]["shape_threshold"] = o.shape_threshold;
    out["settling"]["shape_time"] = shape >= 0 ? Json(shape) : Json(nullptr);
    out["final_period"] = FinalPeriodFidelity(r, period, reference);
  }
  // Every stride-th sample; all of them are among the kept columns (see SamplingFor).
  const Eigen::Index stride = StrideOf(r.samples, o);
  std::vector<Eigen::Index> cols;
  for (std::size_t c = 0; c < r.kept.size(); ++c) {
    if (r.kept[c] % stride == 0) cols.push_back(static_cast<Eigen::Index>(c));
  }
  Json times = Json::array();
  Eigen::MatrixXd zs(r.states.rows(), static_cast<Eigen::Index>(cols.size()));
  Eigen::MatrixXd us(r.inputs.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j) {
    const Eigen::Index c = cols[j], jj = static_cast<Eigen::Index>(j);
    times.push_back(r.times(c));
    zs.col(jj) = r.states.col(c);
    us.col(jj) = r.inputs.col(c);
  }
  out["samples"] = {{"stride", stride}, {"times", times}, {"states", ToJson(zs)}, {"inputs", ToJson(us)}};
  out["statistics"] = {{"samples_computed", r.samples},
                       {"samples_stored", r.kept.size()},
                       {"sample_step", r.dt},
                       {"matrix_exponentials", 1}};
  return out;
}

}  // namespace modeshaper::sim
