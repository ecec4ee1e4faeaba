// The `specify` job kind: JSON <-> SpecifyProblem / SpecifyResult.
#include <numbers>
#include <sstream>

#include "core/kinds.h"
#include "modeshaper/spec/specify.h"
#include "sim/sim_json.h"

namespace modeshaper::internal {
namespace {

using spec::Completion;
using spec::SpecifyProblem;
using spec::Trajectory;
using spec::Waveform;
using spec::WaveformType;

Waveform ReadWaveform(const Reader& t) {
  Waveform w;
  Reader type = t.At("waveform");
  const std::string name = type.String();
  if (name == "square") w.type = WaveformType::kSquare;
  else if (name == "pulse") w.type = WaveformType::kPulse;
  else if (name == "sine") w.type = WaveformType::kSine;
  else if (name == "triangle") w.type = WaveformType::kTriangle;
  else type.Fail("unknown waveform '" + name + "' (known: square, pulse, sine, triangle)");
  w.amplitude = t.Number("amplitude", 1.0);
  w.duty = t.Number("duty", 0.5);
  w.phase = t.Number("phase", 0.0);
  w.offset = t.Number("offset", 0.0);
  const bool open_ok = w.type == WaveformType::kTriangle;
  if (!(w.duty >= 0 && w.duty <= 1) || (!open_ok && w.type != WaveformType::kSine && !(w.duty > 0))) {
    t.At("duty").Fail("= " + std::to_string(w.duty) + (open_ok ? ": must be in [0, 1]" : ": must be in (0, 1]"));
  }
  return w;
}

Trajectory ReadTrajectory(const Reader& t, double period) {
  t.OnlyKeys({"name", "waveform", "amplitude", "duty", "phase", "offset", "samples", "times"});
  Trajectory tr;
  tr.name = t.String("name", "");
  const bool has_wave = t.Has("waveform");
  const bool has_samples = t.Has("samples");
  if (has_wave == has_samples) t.Fail("give exactly one of 'waveform' or 'samples'");
  if (has_wave) {
    tr.waveform = ReadWaveform(t);
    return tr;
  }
  Reader s = t.At("samples");
  tr.samples = s.Numbers();
  if (tr.samples.size() < 3) s.Fail("needs at least 3 samples over the period, got " + std::to_string(tr.samples.size()));
  if (auto times = t.Find("times")) {
    tr.times = times->Numbers();
    if (tr.times.size() != tr.samples.size()) {
      times->Fail("has " + std::to_string(tr.times.size()) + " entries, samples has " + std::to_string(tr.samples.size()));
    }
    for (std::size_t i = 1; i < tr.times.size(); ++i) {
      if (!(tr.times[i] > tr.times[i - 1])) times->At(i).Fail("times must be strictly increasing");
    }
    const double span = tr.times.back() - tr.times.front();
    if (span > period * (1 + 1e-12)) {
      times->Fail("samples span " + std::to_string(span) + " s, more than one period (" + std::to_string(period) + " s)");
    }
    if (std::abs(span - period) <= 1e-12 * period) {
      const double a = tr.samples.front(), b = tr.samples.back();
      const double scale = std::max({1e-300, std::abs(a), std::abs(b)});
      if (std::abs(a - b) > 1e-9 * scale) {
        s.Fail("not periodic: the sample at t0 + P (" + std::to_string(b) + ") differs from the one at t0 (" +
               std::to_string(a) + ")");
      }
    }
  }
  return tr;
}

void ReadCompletion(const Reader& spec, SpecifyProblem* p) {
  auto c = spec.Find("completion");
  if (!c) return;
  std::string type = c->json().is_string() ? c->String() : c->String("type");
  if (c->json().is_object()) c->OnlyKeys({"type", "order", "a21", "a22"});
  if (type == "none") {
    p->completion = Completion::kNone;
  } else if (type == "mechanical") {
    p->completion = Completion::kMechanical;
    const std::string order = c->json().is_object() ? c->String("order", "velocity_first") : "velocity_first";
    if (order != "velocity_first" && order != "position_first") {
      c->At("order").Fail("must be 'velocity_first' or 'position_first'");
    }
    p->velocity_first = order == "velocity_first";
  } else if (type == "general") {
    p->completion = Completion::kGeneral;
    p->a21 = c->At("a21").Matrix();
    p->a22 = c->At("a22").Matrix();
    const auto n = static_cast<Eigen::Index>(p->trajectories.size());
    if (p->a22.rows() != p->a22.cols() || p->a22.rows() == 0) c->At("a22").Fail("must be square and non-empty");
    if (p->a21.rows() != p->a22.rows() || p->a21.cols() != n) {
      c->At("a21").Fail("must be " + std::to_string(p->a22.rows()) + " x " + std::to_string(n) +
                        " (derived states x specified states)");
    }
  } else {
    (c->json().is_string() ? *c : c->At("type")).Fail("unknown completion '" + type + "' (known: none, mechanical, general)");
  }
}

int StatesOf(const SpecifyProblem& p) {
  const int n = static_cast<int>(p.trajectories.size());
  if (p.completion == Completion::kMechanical) return 2 * n;
  if (p.completion == Completion::kGeneral) return n + static_cast<int>(p.a22.rows());
  return n;
}

Eigen::MatrixXd ReadInputs(const Reader& spec, int states) {
  auto in = spec.Find("inputs");
  if (!in) return {};
  in->OnlyKeys({"matrix", "columns"});
  if (in->Has("matrix") == in->Has("columns")) in->Fail("give exactly one of 'matrix' or 'columns'");
  if (auto m = in->Find("matrix")) {
    Eigen::MatrixXd b = m->Matrix();
    if (b.rows() != states || b.cols() == 0) {
      m->Fail("must have N = " + std::to_string(states) + " rows and at least one column, got " +
              std::to_string(b.rows()) + " x " + std::to_string(b.cols()));
    }
    return b;
  }
  Reader cols = in->At("columns");
  if (cols.Size() == 0) cols.Fail("must list at least one state (1-based)");
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(states, static_cast<Eigen::Index>(cols.Size()));
  for (std::size_t k = 0; k < cols.Size(); ++k) {
    long long s = cols.At(k).Integer();
    if (s < 1 || s > states) cols.At(k).Fail("= " + std::to_string(s) + ": must be a state in [1, " + std::to_string(states) + "]");
    b(s - 1, static_cast<Eigen::Index>(k)) = 1.0;
  }
  return b;
}

SpecifyProblem ReadProblem(const Reader& spec) {
  spec.OnlyKeys({"period", "harmonics", "damping_ratio", "trajectories", "completion", "inputs",
                 "real_tolerance", "condition_limit", "simulate"});
  SpecifyProblem p;
  p.period = spec.Positive("period");
  p.harmonics = static_cast<int>(spec.IntegerIn("harmonics", 1, 100000, 0));
  p.zeta = spec.Number("damping_ratio", p.zeta);
  if (!(p.zeta > 0 && p.zeta < 1)) {
    spec.At("damping_ratio").Fail("= " + std::to_string(p.zeta) + ": must be in (0, 1) (light damping keeps the design stable)");
  }
  Reader trs = spec.At("trajectories");
  if (trs.Size() == 0) trs.Fail("must not be empty");
  if (trs.Size() > 5000) trs.Fail("at most 5000 trajectories", ErrorCode::kTooLarge);
  for (std::size_t i = 0; i < trs.Size(); ++i) p.trajectories.push_back(ReadTrajectory(trs.At(i), p.period));
  ReadCompletion(spec, &p);
  p.input_matrix = ReadInputs(spec, StatesOf(p));
  p.real_tolerance = spec.Number("real_tolerance", p.real_tolerance);
  p.condition_limit = spec.Number("condition_limit", p.condition_limit);
  if (!(p.real_tolerance > 0)) spec.At("real_tolerance").Fail("must be > 0");
  if (!(p.condition_limit > 1)) spec.At("condition_limit").Fail("must be > 1");
  return p;
}

struct SimulateOptions {
  bool enabled = false;
  double duration = 0, rate = 0;
  bool exact = true;
  bool from_rest = true;
  sim::ResponseOptions response;
};

SimulateOptions ReadSimulate(const Reader& spec, double period) {
  SimulateOptions o;
  auto s = spec.Find("simulate");
  if (!s) return o;
  s->OnlyKeys({"duration", "sample_rate", "forcing", "initial_state", "settling_tolerance", "max_output_samples"});
  o.enabled = true;
  o.duration = s->Positive("duration");
  o.rate = s->Positive("sample_rate");
  if (o.duration * o.rate > 5e6) s->Fail("duration * sample_rate must be <= 5e6 samples", ErrorCode::kTooLarge);
  const std::string forcing = s->String("forcing", "exact");
  if (forcing != "exact" && forcing != "approximate") s->At("forcing").Fail("must be 'exact' or 'approximate'");
  o.exact = forcing == "exact";
  const std::string init = s->String("initial_state", "rest");
  if (init != "rest" && init != "steady_state") s->At("initial_state").Fail("must be 'rest' or 'steady_state'");
  o.from_rest = init == "rest";
  o.response = sim::ReadResponseOptions(*s);
  o.response.period = period;
  return o;
}

Json ForcingJson(const spec::ForcingSolution& f, double omega, std::string_view equation) {
  Json harmonics = Json::array();
  auto u = spec::ForcingInput(f, omega);
  Json sines = sim::SinusoidsJson(u);
  for (Eigen::Index n = 0; n < f.phasors.cols(); ++n) {
    Json h = sines[static_cast<std::size_t>(n)];
    h["harmonic"] = n + 1;
    h["residual"] = f.residual(n);
    harmonics.push_back(h);
  }
  return {{"equation", equation}, {"sinusoids", harmonics}, {"fidelity", ToJson(f.fidelity)}};
}

Json ResultJson(const SpecifyProblem& p, const spec::SpecifyResult& r) {
  Json eig = Json::array();
  for (Eigen::Index i = 0; i < r.lambda.size(); ++i) eig.push_back(ToJson(r.lambda(i)));
  Json out = {
      {"states", r.states},
      {"harmonics", r.harmonics},
      {"period", p.period},
      {"omega", r.omega},
      {"damping_ratio", p.zeta},
      {"unspecified_eigenstates", r.states - 2 * r.harmonics},
      {"fourier", {{"coefficients", ToJson(r.fourier)}, {"dc_removed", ToJson(r.dc)}}},
      {"eigenvectors", ToJson(r.x)},
      {"eigenvalues", eig},
      {"checks", {{"condition_number", r.condition}}},
      {"fidelity", {{"fourier_vs_desired", {{"correlation", ToJson(r.fourier_fidelity)},
                                            {"relative_rms", ToJson(r.fourier_rms)}}}}},
  };
  int closed_form = 0;
  for (const auto& tr : p.trajectories) closed_form += tr.waveform ? 1 : 0;
  out["statistics"] = {{"trajectories", p.trajectories.size()},
                       {"closed_form_trajectories", closed_form},
                       {"sampled_trajectories", static_cast<int>(p.trajectories.size()) - closed_form}};
  if (!r.complete) {
    out["a_tilde"] = nullptr;
    out["note"] = "H < N/2: the remaining eigenstates are unspecified, so A~ is not determined; "
                  "pass X and Lambda to factorize or optimize";
    return out;
  }
  out["a_tilde"] = ToJson(r.a);
  out["statistics"]["input_rank"] = r.input_rank;
  out["statistics"]["forcing_solver"] = r.modal_forcing ? "modal: one factorisation of B' = X~^-1 B (full row rank)"
                                                        : "least squares per harmonic (fewer inputs than states)";
  out["checks"]["imag_residual"] = r.imag_residual;
  out["checks"]["real_tolerance"] = p.real_tolerance;
  out["checks"]["eigenvalue_relative_error"] = r.eigen_error;
  out["achieved_eigenvalues"] = ToJson(r.eigenvalues);
  out["forcing"] = {{"inputs", r.input_matrix.cols()},
                    {"input_matrix", ToJson(r.input_matrix)},
                    {"modal_gain", ToJson(r.modal_gain)},
                    {"exact", ForcingJson(*r.exact, r.omega, "eq. 52: F = X G U, least squares")},
                    {"approximate", ForcingJson(*r.approx, r.omega, "eq. 55: u_n = 2 G_n(j n w)^-1")}};
  return out;
}

std::string Num(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

// A few lines a person reads first (the CLI's `summary`).
Json SummaryLines(const Json& r) {
  Json lines = Json::array();
  lines.push_back("N = " + std::to_string(r["states"].get<int>()) + " states, H = " +
                  std::to_string(r["harmonics"].get<int>()) + " harmonics, period " +
                  Num(r["period"].get<double>(), 6) + " s, zeta " + Num(r["damping_ratio"].get<double>()));
  auto min_of = [](const Json& v) {
    double m = 1e300;
    for (const auto& x : v) m = std::min(m, x.get<double>());
    return m;
  };
  lines.push_back("Fourier representation vs desired: correlation (eq. 16) min " +
                  Num(min_of(r["fidelity"]["fourier_vs_desired"]["correlation"]), 4));
  if (r["a_tilde"].is_null()) {
    lines.push_back(std::to_string(r["unspecified_eigenstates"].get<int>()) + " eigenstates unspecified: A~ not determined");
    return lines;
  }
  const Json& c = r["checks"];
  lines.push_back("A~ = X Lambda X^-1 real (max |Im| " + Num(c["imag_residual"].get<double>()) +
                  "), eigenvalues match to " + Num(c["eigenvalue_relative_error"].get<double>()) +
                  " relative, cond(X~) = " + Num(c["condition_number"].get<double>()));
  const Json& f = r["forcing"];
  double worst = 0;
  for (const auto& h : f["exact"]["sinusoids"]) worst = std::max(worst, h["residual"].get<double>());
  lines.push_back(std::to_string(f["inputs"].get<int>()) + " input(s): exact forcing (eq. 52) residual max " + Num(worst) +
                  ", predicted fidelity min " + Num(min_of(f["exact"]["fidelity"]), 6) +
                  "; light-damping forcing (eq. 55) fidelity min " + Num(min_of(f["approximate"]["fidelity"]), 6));
  if (r.contains("simulation")) {
    const Json& st = r["simulation"]["settling"];
    std::string line = "simulation from " + r["simulation"]["initial_state"].get<std::string>() + ": ";
    line += st["reached"].get<bool>() ? "within " + Num(100 * st["tolerance"].get<double>()) + " % of steady state after " +
                                           Num(st["time"].get<double>(), 5) + " s"
                                     : "not within " + Num(100 * st["tolerance"].get<double>()) +
                                           " % of steady state in the run (predicted at " +
                                           (st["predicted_time"].is_null() ? std::string("never") : Num(st["predicted_time"].get<double>(), 5) + " s") + ")";
    if (st.contains("shape_time"))
      line += st["shape_time"].is_null() ? "; shape never correlated >= 0.99"
                                         : "; shape correlation >= 0.99 from " + Num(st["shape_time"].get<double>(), 5) + " s";
    lines.push_back(line);
    const Json& fp = r["simulation"]["final_period"];
    if (!fp.is_null() && fp.contains("correlation_vs_reference"))
      lines.push_back("final period vs Fourier representation: correlation min " + Num(min_of(fp["correlation_vs_reference"]), 6));
  }
  return lines;
}

Json SimulationJson(const SpecifyProblem& p, const spec::SpecifyResult& r, const SimulateOptions& o,
                    const JobContext& ctx) {
  const auto u = spec::ForcingInput(o.exact ? *r.exact : *r.approx, r.omega);
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(r.states);
  if (!o.from_rest) z0 = sim::EvaluatePhasors(sim::SteadyStatePhasors(r.a, r.input_matrix, u), u, 0.0);
  // Reference: the Fourier representation, sampled over one period.
  sim::Reference ref;
  ref.period = p.period;
  const int k = 512;
  Eigen::VectorXd times(k);
  for (int i = 0; i < k; ++i) times(i) = p.period * i / k;
  ref.states = spec::FourierRepresentation(r.x, p.period, times);
  const sim::Sampling sampling = sim::SamplingFor(o.response, &ref, o.duration, o.rate);
  sim::LtiResponse resp = sim::SimulateLti(r.a, r.input_matrix, u, z0, o.duration, o.rate, &ctx, sampling);
  Json out = sim::ResponseJson(resp, o.response, &ref);
  out["forcing"] = o.exact ? "exact" : "approximate";
  out["initial_state"] = o.from_rest ? "rest" : "steady_state";
  out["reference"] = "fourier_representation";
  return out;
}

}  // namespace

JobKind SpecifyKind() {
  JobKind k;
  k.name = "specify";
  k.summary = "periodic trajectories -> Fourier coefficients, X, Lambda, A~, forcing (ch. IV)";
  k.validate = [](const Reader& spec) {
    SpecifyProblem p = ReadProblem(spec);
    ReadSimulate(spec, p.period);
    spec::CheckSpecification(p);  // odd N, H > N/2, H above what the samples resolve
  };
  k.run = [](const Reader& spec, JobContext& ctx) {
    SpecifyProblem p = ReadProblem(spec);
    SimulateOptions sim_opts = ReadSimulate(spec, p.period);
    ctx.Progress(0.1, "fourier");
    spec::SpecifyResult r = spec::Specify(p);
    Json out = ResultJson(p, r);
    if (sim_opts.enabled && r.complete) {
      ctx.Progress(0.5, "simulate");
      try {
        out["simulation"] = SimulationJson(p, r, sim_opts, ctx);
      } catch (const JobError& e) {
        if (e.error().code != ErrorCode::kResonantInput) throw;
        // Only a vanishing damping ratio puts a harmonic on an eigenvalue of A~.
        throw JobError(ErrorCode::kResonantInput, spec.path() + "/damping_ratio",
                       spec.path() + "/damping_ratio = " + Num(p.zeta) + ": too small to simulate, " + e.error().message);
      }
    }
    out["summary"] = SummaryLines(out);
    return out;
  };
  return k;
}

}  // namespace modeshaper::internal
