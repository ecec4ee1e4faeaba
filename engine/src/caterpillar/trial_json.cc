#include "caterpillar/trial_json.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

namespace modeshaper::caterpillar {
namespace {

constexpr int kMaxLinks = 200;
constexpr int kMaxFrames = 200000;

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double PositiveOr(const Reader& r, std::string_view key, double fallback) {
  const double v = r.Number(key, fallback);
  if (!(v > 0)) r.At(key).Fail("= " + Num(v) + ": must be > 0");
  return v;
}

double InRange(const Reader& r, std::string_view key, double fallback, double lo, double hi, std::string_view rule) {
  const double v = r.Number(key, fallback);
  if (!(v >= lo && v <= hi)) r.At(key).Fail("= " + Num(v) + ": " + std::string(rule));
  return v;
}

std::vector<Link> ReadLinks(const Reader& model) {
  auto links = model.Find("links");
  if (!links) return ManducaModel().links;
  if (links->Size() == 0) links->Fail("must list at least one link");
  if (links->Size() > kMaxLinks) links->Fail("at most " + std::to_string(kMaxLinks) + " links", ErrorCode::kTooLarge);
  std::vector<Link> out;
  for (std::size_t i = 0; i < links->Size(); ++i) {
    Reader l = links->At(i);
    l.OnlyKeys({"mass", "inertia", "length"});
    out.push_back({l.Positive("mass"), l.Positive("inertia"), l.Positive("length")});
  }
  return out;
}

std::vector<Proleg> ReadProlegs(const Reader& model, int links) {
  auto legs = model.Find("prolegs");
  if (!legs) {
    if (links != 12) model.At("prolegs").Fail("is required when the model does not have the thesis' 12 links");
    return ManducaProlegs(0.003);
  }
  if (legs->Size() == 0) legs->Fail("must list at least one proleg");
  std::vector<Proleg> out;
  for (std::size_t i = 0; i < legs->Size(); ++i) {
    Reader p = legs->At(i);
    p.OnlyKeys({"name", "joint", "offset"});
    Proleg leg;
    leg.name = p.String("name", "P" + std::to_string(i + 1));
    leg.joint = static_cast<int>(p.Integer("joint"));
    if (leg.joint < 0 || leg.joint > links - 1) {
      p.At("joint").Fail("= " + std::to_string(leg.joint) + ": must be a joint in [0, " + std::to_string(links - 1) +
                         "] (joint " + std::to_string(links) + " is the thorax boundary, which has no proleg)");
    }
    leg.offset = p.Number("offset", 0.003);
    if (!(leg.offset >= 0)) p.At("offset").Fail("= " + Num(leg.offset) + ": must be >= 0");
    for (const Proleg& q : out) {
      if (q.joint == leg.joint) p.At("joint").Fail("= " + std::to_string(leg.joint) + ": joint already has proleg '" + q.name + "'");
      if (q.name == leg.name) p.At("name").Fail("'" + leg.name + "' is used twice");
    }
    out.push_back(leg);
  }
  // "No link is attached to more than one proleg" (II.1).
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (std::abs(out[i].joint - out[j].joint) == 1) {
        legs->At(i).At("joint").Fail("= " + std::to_string(out[i].joint) + ": link " +
                                     std::to_string(std::max(out[i].joint, out[j].joint)) + " would carry two prolegs ('" +
                                     out[j].name + "' and '" + out[i].name + "')");
      }
    }
  }
  return out;
}

std::vector<Marker> ReadMarkers(const Reader& model, int links) {
  auto marks = model.Find("markers");
  if (!marks) return DefaultMarkers(links);
  std::vector<Marker> out;
  for (std::size_t i = 0; i < marks->Size(); ++i) {
    Reader r = marks->At(i);
    r.OnlyKeys({"name", "link", "axial_fraction", "transverse_offset"});
    Marker mk;
    mk.name = r.String("name", "M" + std::to_string(i + 1));
    mk.link = static_cast<int>(r.Integer("link"));
    if (mk.link < 1 || mk.link > links) {
      r.At("link").Fail("= " + std::to_string(mk.link) + ": no such link (the model has links 1.." + std::to_string(links) + ")");
    }
    mk.axial_fraction = InRange(r, "axial_fraction", 0.5, 0, 1, "must be in [0, 1] (eq. 7: 0 at the anterior joint)");
    mk.transverse_offset = r.Number("transverse_offset", 0.0);
    out.push_back(mk);
  }
  const std::size_t needed = static_cast<std::size_t>(links) + 1;
  if (out.size() < needed) {
    marks->Fail("has " + std::to_string(out.size()) + " markers; " + std::to_string(2 + 2 * links) +
                " configuration variables need at least " + std::to_string(needed));
  }
  return out;
}

CaterpillarModel ReadModel(const Reader& spec) {
  CaterpillarModel m;
  auto model = spec.Find("model");
  const Json empty = Json::object();
  Reader r = model ? *model : Reader(empty, spec.path() + "/model");
  r.OnlyKeys({"links", "prolegs", "markers", "gravity", "ground_height"});
  m.links = ReadLinks(r);
  m.prolegs = ReadProlegs(r, m.LinkCount());
  m.markers = ReadMarkers(r, m.LinkCount());
  m.gravity = PositiveOr(r, "gravity", 9.81);
  m.ground_height = r.Number("ground_height", 0.0);
  // The markers must determine every configuration variable (eq. 9 has a unique minimiser).
  Eigen::VectorXd z = Eigen::VectorXd::Zero(m.ConfigurationSize());
  for (int k = 1; k <= m.LinkCount(); ++k) {
    z(2 * k) = m.links[static_cast<std::size_t>(k - 1)].length;
    z(2 * k + 1) = 0.1 * std::sin(k);
  }
  const int rank = MarkerRank(m, z);
  if (rank < m.ConfigurationSize()) {
    (model && model->Has("markers") ? model->At("markers") : r).Fail(
        "the markers determine only " + std::to_string(rank) + " of the " + std::to_string(m.ConfigurationSize()) +
        " configuration variables (every link needs a marker, link 1 two at different axial fractions)");
  }
  return m;
}

CrawlOptions ReadSynthetic(const Reader& s, std::uint64_t seed) {
  s.OnlyKeys({"period", "sample_rate", "frames", "step_length", "lift_height", "body_height", "swing_fraction",
              "wave_span", "start_phase", "marker_noise", "force_noise", "self_stress"});
  CrawlOptions o;
  o.period = PositiveOr(s, "period", o.period);
  o.sample_rate = PositiveOr(s, "sample_rate", o.sample_rate);
  o.frames = static_cast<int>(s.IntegerIn("frames", 2, kMaxFrames, static_cast<long long>(std::lround(o.period * o.sample_rate))));
  o.step_length = InRange(s, "step_length", o.step_length, 0, 1, "must be in [0, 1] m");
  o.lift_height = InRange(s, "lift_height", o.lift_height, 0, 1, "must be in [0, 1] m");
  o.body_height = PositiveOr(s, "body_height", o.body_height);
  o.swing_fraction = InRange(s, "swing_fraction", o.swing_fraction, 0.01, 0.95, "must be in [0.01, 0.95]");
  o.wave_span = InRange(s, "wave_span", o.wave_span, 0, 1, "must be in [0, 1]");
  o.start_phase = InRange(s, "start_phase", o.start_phase, 0, 1, "must be in [0, 1]");
  o.marker_noise = InRange(s, "marker_noise", 0, 0, 0.01, "must be in [0, 0.01] m");
  o.force_noise = InRange(s, "force_noise", 0, 0, 1, "must be in [0, 1] body weights");
  o.self_stress = InRange(s, "self_stress", 0, -10, 10, "must be in [-10, 10] body weights");
  o.seed = seed;
  return o;
}

std::string Lower(const std::string& name) {
  std::string s;
  for (char c : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool IsTimeColumn(const std::string& name) {
  const std::string s = Lower(name);
  return s == "frame" || s == "time" || s == "t" || s == "time_s";
}

// Frames x values of a CSV or JSON table. `time` receives the first column when it is frame/time.
// A file reference the client did not resolve (modeshaper/io/file_refs.h).
void RejectFileReference(const Reader& r, std::string_view key, std::string_view instead) {
  if (r.Has(key)) {
    r.At(key).Fail("is a file reference, read by the modeshaper CLI (run, validate, submit) before the job reaches the "
                   "engine; other clients must send " + std::string(instead));
  }
}

Eigen::MatrixXd ReadTable(const Reader& r, std::string_view what, Eigen::VectorXd* time, std::string* time_kind) {
  RejectFileReference(r, "csv_file", "the file's text as 'csv'");
  r.OnlyKeys({"csv", "frames", "times"});
  if (r.Has("csv") == r.Has("frames")) r.Fail("give exactly one of 'csv' (text) or 'frames' (array of rows)");
  if (auto csv = r.Find("csv")) {
    CsvTable t = ParseCsv(*csv);
    const bool timed = !t.header.empty() && IsTimeColumn(t.header.front());
    if (timed) {
      *time = t.values.col(0);
      *time_kind = Lower(t.header.front());  // "frame" (index) or a time in seconds
      for (Eigen::Index i = 0; i < time->size(); ++i) {
        if (!std::isfinite((*time)(i))) csv->Fail("row " + std::to_string(i + 2) + ": the " + t.header.front() + " cell is empty or not a number");
      }
    }
    Eigen::MatrixXd v = timed ? Eigen::MatrixXd(t.values.rightCols(t.values.cols() - 1)) : t.values;
    return v;
  }
  Reader rows = r.At("frames");
  if (rows.Size() == 0) rows.Fail("must hold at least one frame");
  if (rows.Size() > kMaxFrames) rows.Fail("at most " + std::to_string(kMaxFrames) + " frames", ErrorCode::kTooLarge);
  const std::size_t width = rows.At(0).Size();
  Eigen::MatrixXd v(static_cast<Eigen::Index>(rows.Size()), static_cast<Eigen::Index>(width));
  for (std::size_t f = 0; f < rows.Size(); ++f) {
    Reader row = rows.At(f);
    if (row.Size() != width) row.Fail("has " + std::to_string(row.Size()) + " values, frame 0 has " + std::to_string(width) + " (" + std::string(what) + ")");
    for (std::size_t c = 0; c < width; ++c) {
      const Json& cell = row.At(c).json();
      v(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) =
          cell.is_null() ? std::numeric_limits<double>::quiet_NaN() : row.At(c).Number();
    }
  }
  if (auto times = r.Find("times")) {
    *time = times->Vector();
    *time_kind = "time";
    if (time->size() != v.rows()) times->Fail("has " + std::to_string(time->size()) + " entries, frames has " + std::to_string(v.rows()));
  }
  return v;
}

std::vector<std::vector<bool>> ReadStance(const Reader& c, const CaterpillarModel& m, const Eigen::VectorXd& times,
                                          ContactTemplate* tmpl) {
  RejectFileReference(c, "json_file", "the template itself");
  c.OnlyKeys({"period", "phase_at_first_frame", "prolegs", "stance"});
  const std::size_t np = m.prolegs.size();
  if (c.Has("stance") == c.Has("prolegs")) c.Fail("give exactly one of 'prolegs' (swing template) or 'stance' (per frame)");
  if (auto st = c.Find("stance")) {
    if (st->Size() != static_cast<std::size_t>(times.size())) {
      st->Fail("has " + std::to_string(st->Size()) + " frames, the marker tracks have " + std::to_string(times.size()));
    }
    std::vector<std::vector<bool>> out;
    for (std::size_t f = 0; f < st->Size(); ++f) {
      Reader row = st->At(f);
      if (row.Size() != np) row.Fail("has " + std::to_string(row.Size()) + " entries, the model has " + std::to_string(np) + " prolegs");
      std::vector<bool> s;
      for (std::size_t p = 0; p < np; ++p) {
        const Json& v = row.At(p).json();
        if (v.is_boolean()) s.push_back(v.get<bool>());
        else if (v.is_number_integer() && (v.get<long long>() == 0 || v.get<long long>() == 1)) s.push_back(v.get<long long>() == 1);
        else row.At(p).Fail("must be true/false or 1/0 (1 = stance)");
      }
      out.push_back(s);
    }
    return out;
  }
  tmpl->period = c.Positive("period");
  tmpl->phase_at_first_frame = InRange(c, "phase_at_first_frame", 0, 0, 1, "must be in [0, 1]");
  Reader legs = c.At("prolegs");
  tmpl->swing.assign(np, {});
  std::vector<bool> seen(np, false);
  for (std::size_t i = 0; i < legs.Size(); ++i) {
    Reader l = legs.At(i);
    l.OnlyKeys({"name", "swing"});
    const std::string name = l.String("name");
    std::size_t p = np;
    for (std::size_t q = 0; q < np; ++q) {
      if (m.prolegs[q].name == name) p = q;
    }
    if (p == np) l.At("name").Fail("'" + name + "' names no proleg of the model");
    if (seen[p]) l.At("name").Fail("'" + name + "' is listed twice");
    seen[p] = true;
    Reader sw = l.At("swing");
    for (std::size_t k = 0; k < sw.Size(); ++k) {
      Reader iv = sw.At(k);
      if (iv.Size() != 2) iv.Fail("must be [start, end] as gait fractions");
      const double a = iv.At(std::size_t{0}).Number(), b = iv.At(1).Number();
      if (!(a >= 0 && a < 1)) iv.At(std::size_t{0}).Fail("= " + Num(a) + ": start must be in [0, 1)");
      if (!(b > a && b - a < 1)) iv.At(1).Fail("= " + Num(b) + ": end must exceed start by less than one period");
      tmpl->swing[p].push_back({a, b});
    }
  }
  for (std::size_t p = 0; p < np; ++p) {
    if (!seen[p]) legs.Fail("has no entry for proleg '" + m.prolegs[p].name + "' (give \"swing\": [] if it never lifts)");
  }
  return StanceFromTemplate(*tmpl, times);
}

Trial ReadRecordedTrial(const Reader& t, const CaterpillarModel& m) {
  t.OnlyKeys({"sample_rate", "markers", "ground_reactions", "contacts"});
  Trial trial;
  trial.sample_rate = t.Positive("sample_rate");
  Eigen::VectorXd time;
  std::string time_kind;
  Reader mk = t.At("markers");
  trial.markers = ReadTable(mk, "marker tracks", &time, &time_kind);
  const auto nm = static_cast<Eigen::Index>(m.markers.size());
  if (trial.markers.cols() != 2 * nm) {
    mk.Fail("has " + std::to_string(trial.markers.cols()) + " coordinate columns; the model's " + std::to_string(nm) +
            " markers need " + std::to_string(2 * nm) + " (x, y per marker)");
  }
  for (Eigen::Index f = 0; f < trial.markers.rows(); ++f) {
    for (Eigen::Index j = 0; j < nm; ++j) {
      if (!std::isfinite(trial.markers(f, 2 * j)) || !std::isfinite(trial.markers(f, 2 * j + 1))) {
        mk.Fail("frame " + std::to_string(f) + ": marker " + std::to_string(j + 1) + " ('" + m.markers[static_cast<std::size_t>(j)].name +
                "') is missing; every marker is needed in every frame (the configuration is exactly determined)");
      }
    }
  }
  const auto frames = trial.markers.rows();
  if (frames < 2) mk.Fail("needs at least 2 frames");
  if (time.size() == 0) {
    trial.times = Eigen::VectorXd::LinSpaced(frames, 0.0, static_cast<double>(frames - 1) / trial.sample_rate);
  } else {
    const double scale = time_kind == "frame" ? 1.0 / trial.sample_rate : 1.0;
    trial.times = (time.array() - time(0)) * scale;
    const double dt = 1.0 / trial.sample_rate;
    for (Eigen::Index f = 1; f < frames; ++f) {
      if (std::abs(trial.times(f) - trial.times(f - 1) - dt) > 1e-6 * dt + 1e-9) {
        mk.Fail("frame " + std::to_string(f) + ": samples must be uniform at sample_rate (" + Num(trial.sample_rate) +
                " Hz); step is " + Num(trial.times(f) - trial.times(f - 1)) + " s");
      }
    }
  }
  Reader gr = t.At("ground_reactions");
  Eigen::VectorXd gtime;
  std::string gkind;
  trial.reactions = ReadTable(gr, "ground reactions", &gtime, &gkind);
  const auto np = static_cast<Eigen::Index>(m.prolegs.size());
  if (trial.reactions.rows() != frames) {
    gr.Fail("has " + std::to_string(trial.reactions.rows()) + " frames, the marker tracks have " + std::to_string(frames));
  }
  if (trial.reactions.cols() != 2 * np) {
    gr.Fail("has " + std::to_string(trial.reactions.cols()) + " force columns; the model's " + std::to_string(np) +
            " prolegs need " + std::to_string(2 * np) + " (x, y per proleg)");
  }
  if (gtime.size() > 0) {
    // Its own frame/time column: the same uniform sampling as the markers (each table's first
    // sample is its time origin, since marker and force-plate clocks need not agree).
    const double scale = gkind == "frame" ? 1.0 / trial.sample_rate : 1.0;
    const double dt = 1.0 / trial.sample_rate;
    for (Eigen::Index f = 1; f < frames; ++f) {
      const double at = (gtime(f) - gtime(0)) * scale;
      if (std::abs(at - trial.times(f)) > 1e-6 * dt + 1e-9) {
        gr.Fail("frame " + std::to_string(f) + ": " + gkind + " column gives t = " + Num(at) + " s after its first row, the marker tracks " +
                Num(trial.times(f)) + " s (both must be sampled uniformly at sample_rate " + Num(trial.sample_rate) + " Hz)");
      }
    }
  }
  if (!trial.reactions.allFinite()) gr.Fail("has an empty or non-numeric cell (write 0 for a proleg off the ground)");
  ContactTemplate tmpl;
  Reader contacts = t.At("contacts");
  trial.stance = ReadStance(contacts, m, trial.times, &tmpl);
  const int airborne = FirstAirborneFrame(trial.stance);
  if (airborne >= 0) {
    contacts.Fail("leaves the body airborne: no proleg grips at frame " + std::to_string(airborne) + " (t = " +
                  Num(trial.times(airborne)) + " s)");
  }
  return trial;
}

AnalysisOptions ReadAnalysis(const Reader& spec, bool* both) {
  AnalysisOptions a;
  if (auto ik = spec.Find("inverse_kinematics")) {
    ik->OnlyKeys({"max_iterations", "step_tolerance", "ground_constraint", "min_length_fraction"});
    a.ik.max_iterations = static_cast<int>(ik->IntegerIn("max_iterations", 1, 10000, a.ik.max_iterations));
    a.ik.step_tolerance = PositiveOr(*ik, "step_tolerance", a.ik.step_tolerance);
    a.ik.ground_constraint = ik->Bool("ground_constraint", true);
    a.ik.min_length_fraction = InRange(*ik, "min_length_fraction", a.ik.min_length_fraction, 0.001, 1, "must be in [0.001, 1]");
  }
  auto id = spec.Find("inverse_dynamics");
  if (!id) return a;
  id->OnlyKeys({"mode", "compression", "compression_min", "equilibrium_weight", "internal_weight", "smoothing"});
  const std::string mode = id->String("mode", "quasi_static");
  if (mode == "dynamic") a.id.mode = DynamicsMode::kDynamic;
  else if (mode == "both") *both = true;
  else if (mode != "quasi_static") id->At("mode").Fail("'" + mode + "': must be 'quasi_static', 'dynamic' or 'both'");
  const std::string rule = id->String("compression", "unsupported_links");
  if (rule == "swing_links") a.id.compression = CompressionRule::kSwingLinks;
  else if (rule == "none") a.id.compression = CompressionRule::kNone;
  else if (rule != "unsupported_links") id->At("compression").Fail("'" + rule + "': must be 'unsupported_links', 'swing_links' or 'none'");
  a.id.compression_min = InRange(*id, "compression_min", 0, 0, 1e3, "must be in [0, 1000] N");
  a.id.equilibrium_weight = InRange(*id, "equilibrium_weight", a.id.equilibrium_weight, 1, 1e6, "must be in [1, 1e6]");
  a.id.internal_weight = InRange(*id, "internal_weight", a.id.internal_weight, 1e-9, 1, "must be in [1e-9, 1]");
  if (auto s = id->Find("smoothing")) {
    s->OnlyKeys({"window", "order"});
    a.smoothing.window = static_cast<int>(s->IntegerIn("window", 3, 1001, a.smoothing.window));
    a.smoothing.order = static_cast<int>(s->IntegerIn("order", 2, 10, a.smoothing.order));
    if (a.smoothing.order >= a.smoothing.window) s->At("order").Fail("= " + std::to_string(a.smoothing.order) + ": must be < window");
  }
  return a;
}

}  // namespace

CsvTable ParseCsv(const Reader& text) {
  std::istringstream in(text.String());
  CsvTable t;
  std::string line;
  std::vector<std::vector<double>> rows;
  int line_no = 0;
  auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(s);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!s.empty() && s.back() == ',') cells.emplace_back();
    for (auto& c : cells) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ' || c.back() == '\t')) c.pop_back();
      std::size_t i = 0;
      while (i < c.size() && (c[i] == ' ' || c[i] == '\t')) ++i;
      c = c.substr(i);
    }
    return cells;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    auto cells = split(line);
    if (t.header.empty()) {
      t.header = cells;
      continue;
    }
    if (cells.size() != t.header.size()) {
      text.Fail("line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) + " cells, the header has " +
                std::to_string(t.header.size()));
    }
    if (rows.size() >= static_cast<std::size_t>(kMaxFrames)) text.Fail("more than " + std::to_string(kMaxFrames) + " rows", ErrorCode::kTooLarge);
    std::vector<double> row;
    for (const std::string& c : cells) {
      if (c.empty() || c == "NaN" || c == "nan" || c == "NA") {
        row.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(c, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != c.size() || !std::isfinite(v)) text.Fail("line " + std::to_string(line_no) + ": '" + c + "' is not a number");
      row.push_back(v);
    }
    rows.push_back(row);
  }
  if (t.header.empty() || rows.empty()) text.Fail("needs a header line and at least one data line");
  t.values.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(t.header.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < rows[r].size(); ++c) t.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  }
  return t;
}

CaterpillarJob ReadCaterpillarJob(const Reader& spec, std::uint64_t seed) {
  spec.OnlyKeys({"model", "trial", "inverse_kinematics", "inverse_dynamics", "output"});
  CaterpillarJob job;
  job.model = ReadModel(spec);
  Reader trial = spec.At("trial");
  if (auto s = trial.Find("synthetic")) {
    trial.OnlyKeys({"synthetic"});
    job.synthetic = ReadSynthetic(*s, seed);
    ContactTemplate c;
    c.period = job.synthetic->period;
    c.phase_at_first_frame = job.synthetic->start_phase;
    for (const Proleg& p : job.model.prolegs) {
      const double onset = job.synthetic->wave_span * p.joint / job.model.LinkCount();
      c.swing.push_back({{onset, onset + job.synthetic->swing_fraction}});
    }
    const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(job.synthetic->frames, 0.0,
        static_cast<double>(job.synthetic->frames - 1) / job.synthetic->sample_rate);
    const int airborne = FirstAirborneFrame(StanceFromTemplate(c, times));
    if (airborne >= 0) {
      s->Fail("swing_fraction and wave_span leave the body airborne: no proleg grips at frame " + std::to_string(airborne));
    }
  } else {
    job.trial = ReadRecordedTrial(trial, job.model);
  }
  job.analysis = ReadAnalysis(spec, &job.both_modes);
  const int frames = job.synthetic ? job.synthetic->frames : job.trial.Frames();
  const bool dynamic = job.both_modes || job.analysis.id.mode == DynamicsMode::kDynamic;
  if (dynamic && job.analysis.smoothing.window > frames) {
    spec.At("inverse_dynamics").Fail("smoothing window (" + std::to_string(job.analysis.smoothing.window) +
                                     ") exceeds the frame count (" + std::to_string(frames) + ")");
  }
  if (auto out = spec.Find("output")) {
    out->OnlyKeys({"series"});
    job.series = out->Bool("series", true);
  }
  return job;
}

}  // namespace modeshaper::caterpillar
