// {"type": ..., ...} -> PlantModel, and a PlantModel's design back to JSON.
#include <set>

#include "models/affine_model.h"
#include "models/cavity_chain.h"
#include "models/mass_chain.h"
#include "models/pendulum_chain.h"
#include "models/single_pendulum.h"

namespace modeshaper::models {
namespace {

constexpr long long kMaxElements = 1000;  // links, masses or cavities
constexpr long long kMaxStates = 2000;    // affine structures

// A 1-based index set within [1, n]; all of [1, n] when absent.
std::vector<int> ReadIndexSet(const Reader& r, std::string_view key, int n) {
  std::vector<int> out;
  auto set = r.Find(key);
  if (!set) {
    for (int i = 1; i <= n; ++i) out.push_back(i);
    return out;
  }
  std::set<int> seen;
  for (std::size_t k = 0; k < set->Size(); ++k) {
    Reader e = set->At(k);
    long long v = e.Integer();
    if (v < 1 || v > n) e.Fail("= " + std::to_string(v) + ": must be in [1, " + std::to_string(n) + "] (1-based)");
    if (!seen.insert(static_cast<int>(v)).second) e.Fail("= " + std::to_string(v) + " is listed twice");
    out.push_back(static_cast<int>(v));
  }
  return out;
}

std::unique_ptr<PlantModel> ReadAffine(const Reader& r) {
  Eigen::MatrixXd a0 = r.At("a0").Matrix();
  if (a0.rows() != a0.cols() || a0.rows() == 0) r.At("a0").Fail("must be square and non-empty");
  if (a0.rows() > kMaxStates) r.At("a0").Fail("at most " + std::to_string(kMaxStates) + " states", ErrorCode::kTooLarge);
  std::vector<std::pair<int, int>> free;
  if (auto f = r.Find("free")) {
    for (std::size_t k = 0; k < f->Size(); ++k) {
      Reader e = f->At(k);
      if (e.Size() != 2) e.Fail("expected [row, col] (1-based)");
      free.emplace_back(static_cast<int>(e.At(std::size_t{0}).Integer()) - 1, static_cast<int>(e.At(std::size_t{1}).Integer()) - 1);
    }
  }
  std::vector<EntryEquality> eqs;
  if (auto q = r.Find("equalities")) {
    for (std::size_t k = 0; k < q->Size(); ++k) {
      Reader e = q->At(k);
      e.OnlyKeys({"terms", "rhs", "label"});
      EntryEquality eq;
      eq.rhs = e.Number("rhs", 0.0);
      Reader terms = e.At("terms");
      if (terms.Size() == 0) terms.Fail("must not be empty");
      for (std::size_t t = 0; t < terms.Size(); ++t) {
        Reader term = terms.At(t);
        if (term.Size() != 3) term.Fail("expected [row, col, coefficient] (1-based)");
        eq.terms.push_back({static_cast<int>(term.At(std::size_t{0}).Integer()) - 1,
                            static_cast<int>(term.At(std::size_t{1}).Integer()) - 1, term.At(std::size_t{2}).Number()});
      }
      eqs.push_back(std::move(eq));
    }
  }
  Eigen::MatrixXd b;
  if (auto bm = r.Find("input_matrix")) {
    b = bm->Matrix();
    if (b.rows() != a0.rows()) bm->Fail("must have " + std::to_string(a0.rows()) + " rows");
  }
  return std::make_unique<AffineModel>(std::move(a0), std::move(free), std::move(eqs), std::move(b), r.path());
}

std::unique_ptr<PlantModel> Build(const Reader& r, const std::string& type) {
  if (type == "cavity_chain") {
    r.OnlyKeys({"type", "cavities", "pumped", "parameters", "gains"});
    const int n = static_cast<int>(r.IntegerIn("cavities", 1, kMaxElements));
    return std::make_unique<CavityChain>(n, ReadIndexSet(r, "pumped", n));
  }
  if (type == "mass_chain") {
    r.OnlyKeys({"type", "masses", "actuated", "parameters", "gains"});
    const int n = static_cast<int>(r.IntegerIn("masses", 1, kMaxElements));
    return std::make_unique<MassChain>(n, ReadIndexSet(r, "actuated", n));
  }
  if (type == "pendulum_chain") {
    r.OnlyKeys({"type", "links", "actuated", "actuation", "dampers", "gravity", "parameters", "gains"});
    const int n = static_cast<int>(r.IntegerIn("links", 1, kMaxElements));
    const std::string mode = r.String("actuation", "link");
    if (mode != "link" && mode != "joint") r.At("actuation").Fail("must be 'link' or 'joint'");
    const double g = r.Number("gravity", 9.81);
    if (g < 0) r.At("gravity").Fail("must be >= 0");
    return std::make_unique<PendulumChain>(n, ReadIndexSet(r, "actuated", n),
                                           mode == "link" ? PendulumActuation::kLink : PendulumActuation::kJoint,
                                           r.Bool("dampers", false), g);
  }
  if (type == "single_pendulum") {
    r.OnlyKeys({"type", "actuated", "gravity", "parameters", "gains"});
    const double g = r.Number("gravity", 9.81);
    if (g < 0) r.At("gravity").Fail("must be >= 0");
    return std::make_unique<SinglePendulum>(r.Bool("actuated", true), g);
  }
  if (type == "affine") {
    r.OnlyKeys({"type", "a0", "free", "equalities", "input_matrix", "parameters"});
    return ReadAffine(r);
  }
  std::string known;
  for (const auto& t : ModelTypes()) known += (known.empty() ? "" : ", ") + t;
  r.At("type").Fail("unknown model type '" + type + "' (known: " + known + ")");
}

}  // namespace

std::vector<std::string> ModelTypes() {
  return {"cavity_chain", "mass_chain", "pendulum_chain", "single_pendulum", "affine"};
}

ModelInstance ReadModel(const Reader& r) {
  ModelInstance out;
  out.model = Build(r, r.String("type"));
  out.parameters = out.model->DefaultParameters();
  if (auto ps = r.Find("parameters")) {
    if (!ps->json().is_object()) ps->Fail("expected an object of name: value");
    for (auto it = ps->json().begin(); it != ps->json().end(); ++it) {
      Reader v = ps->At(it.key());
      const int idx = out.model->IndexOf(it.key());
      if (idx < 0) v.Fail("unknown parameter '" + it.key() + "' for model " + out.model->type());
      const auto& info = out.model->parameters()[static_cast<std::size_t>(idx)];
      const double value = v.Number();
      if (!(value >= info.lower && value <= info.upper) || (info.lower == 0.0 && value == 0.0 && info.kind == ParameterKind::kPhysical)) {
        v.Fail("= " + std::to_string(value) + ": " + info.description + " must be > " + std::to_string(info.lower));
      }
      out.parameters(idx) = value;
    }
  }
  if (auto g = r.Find("gains")) {
    Eigen::MatrixXd k = g->Matrix();
    const int n = out.model->states(), m = out.model->inputs();
    if (k.rows() != m || k.cols() != n) {
      g->Fail("must be inputs x states = " + std::to_string(m) + " x " + std::to_string(n));
    }
    const int np = out.model->physical_count();
    for (int c = 0; c < m; ++c)
      for (int j = 0; j < n; ++j) out.parameters(np + c * n + j) = k(c, j);
  }
  return out;
}

Json ModelJson(const PlantModel& m, const Eigen::VectorXd& p) {
  Json params = Json::object(), units = Json::object();
  for (int i = 0; i < m.parameter_count(); ++i) {
    const auto& info = m.parameters()[static_cast<std::size_t>(i)];
    params[info.name] = p(i);
    if (!info.unit.empty()) units[info.name] = info.unit;
  }
  Json states = Json::array();
  for (const auto& s : m.state_info()) states.push_back({{"name", s.name}, {"unit", s.unit}, {"kinematic", s.kinematic}});
  return {{"type", m.type()},
          {"states", states},
          {"parameters", params},
          {"units", units},
          {"a_tilde", ToJson(m.ClosedLoop(p))},
          {"input_matrix", ToJson(m.InputMatrix(p))}};
}

}  // namespace modeshaper::models
