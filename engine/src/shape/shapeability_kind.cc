// The `shapeability` job kind (thesis app. F-G): structure of A~ -> delta (eq. 112-113), the
// winning association of constraints to rows, shapeable or not for Q eigenstates, and the range
// of shapeability at a design (Corollary 1).
#include <cmath>
#include <limits>

#include "core/kinds.h"
#include "modeshaper/shape/shapeability.h"
#include "shape/range.h"
#include "shape/structure.h"

namespace modeshaper::internal {
namespace {

using shape::internal::KinematicMode;

constexpr double kMaxConstraintCells = 2e7;  // constraints x entries they name (dense elimination)

struct RangeSpec {
  Eigen::VectorXd design, lower, upper;
  double tolerance = 1e-6;
};

struct ShapeabilityJob {
  models::ModelInstance model;
  shape::internal::StructureOptions structure;
  shape::ShapeabilityOptions options;
  int eigenstates = -1;  // -1: not asked
  bool has_range = false;
  RangeSpec range;
};

shape::internal::KinematicRows ReadKinematic(const Reader& spec, int n) {
  shape::internal::KinematicRows k;
  auto r = spec.Find("kinematic");
  if (!r) return k;
  if (r->json().is_string()) {
    const std::string mode = r->String();
    if (mode == "auto") k.mode = KinematicMode::kAuto;
    else if (mode == "none") k.mode = KinematicMode::kNone;
    else r->Fail("must be 'auto', 'none' or a list of 1-based rows");
    return k;
  }
  k.mode = KinematicMode::kListed;
  for (std::size_t i = 0; i < r->Size(); ++i) {
    Reader e = r->At(i);
    const long long v = e.Integer();
    if (v < 1 || v > n) e.Fail("= " + std::to_string(v) + ": must be a row in [1, " + std::to_string(n) + "]");
    k.rows.push_back(static_cast<int>(v) - 1);
    k.paths.push_back(e.path());
  }
  return k;
}

// Parameter values by name: {"name": value} or a model/design object {"parameters": {...}}.
void ReadNamedValues(const Reader& r, const models::PlantModel& m, Eigen::VectorXd* p) {
  Reader values = r.Has("parameters") ? r.At("parameters") : r;
  if (!values.json().is_object()) values.Fail("expected an object of parameter name: value");
  for (auto it = values.json().begin(); it != values.json().end(); ++it) {
    Reader v = values.At(it.key());
    const int idx = m.IndexOf(it.key());
    if (idx < 0) v.Fail("unknown parameter '" + it.key() + "' for model " + m.type());
    (*p)(idx) = v.Number();
  }
}

RangeSpec ReadRange(const Reader& r, const ShapeabilityJob& job) {
  r.OnlyKeys({"bounds", "design", "tolerance"});
  const models::PlantModel& m = *job.model.model;
  RangeSpec out;
  out.design = job.model.parameters;
  if (auto d = r.Find("design")) ReadNamedValues(*d, m, &out.design);
  out.tolerance = r.Number("tolerance", 1e-6);
  if (!(out.tolerance >= 0 && out.tolerance < 1)) r.At("tolerance").Fail("must be in [0, 1)");
  const double inf = std::numeric_limits<double>::infinity();
  out.lower = Eigen::VectorXd::Constant(m.parameter_count(), -inf);
  out.upper = Eigen::VectorXd::Constant(m.parameter_count(), inf);
  Reader b = r.At("bounds");
  if (!b.json().is_object()) b.Fail("expected an object of parameter name: [lower, upper]");
  for (auto it = b.json().begin(); it != b.json().end(); ++it) {
    Reader e = b.At(it.key());
    const int idx = m.IndexOf(it.key());
    if (idx < 0) e.Fail("unknown parameter '" + it.key() + "' for model " + m.type());
    if (e.Size() != 2) e.Fail("expected [lower, upper] (null for none)");
    Reader lo = e.At(std::size_t{0}), hi = e.At(std::size_t{1});
    if (!lo.json().is_null()) out.lower(idx) = lo.Number();
    if (!hi.json().is_null()) out.upper(idx) = hi.Number();
    if (!(out.lower(idx) <= out.upper(idx))) e.Fail("lower bound exceeds upper bound");
    const double v = out.design(idx);
    const double slack = out.tolerance * std::max({1.0, std::abs(out.lower(idx)), std::abs(out.upper(idx))});
    if (v < out.lower(idx) - slack || v > out.upper(idx) + slack) {
      e.Fail("design value " + std::to_string(v) + " of " + it.key() + " lies outside its bounds");
    }
  }
  return out;
}

ShapeabilityJob ReadJob(const Reader& spec) {
  spec.OnlyKeys({"model", "kinematic", "eigenstates", "rank_tolerance", "pivot_tolerance", "range"});
  ShapeabilityJob job;
  Reader model = spec.At("model");
  job.model = models::ReadModel(model);
  const models::PlantModel& m = *job.model.model;
  job.structure.kinematic = ReadKinematic(spec, m.states());
  job.structure.rank_tolerance = spec.Number("rank_tolerance", 1e-8);
  if (!(job.structure.rank_tolerance > 0 && job.structure.rank_tolerance < 1e-2)) {
    spec.At("rank_tolerance").Fail("= " + std::to_string(job.structure.rank_tolerance) + ": must be in (0, 1e-2)");
  }
  job.options.pivot_tolerance = spec.Number("pivot_tolerance", 1e-9);
  if (!(job.options.pivot_tolerance > 0 && job.options.pivot_tolerance < 1e-2)) {
    spec.At("pivot_tolerance").Fail("= " + std::to_string(job.options.pivot_tolerance) + ": must be in (0, 1e-2)");
  }
  if (spec.Has("eigenstates")) job.eigenstates = static_cast<int>(spec.IntegerIn("eigenstates", 0, m.states()));
  if (auto r = spec.Find("range")) {
    job.has_range = true;
    job.range = ReadRange(*r, job);
  }
  if (dynamic_cast<const models::AffineModel*>(&m) != nullptr) {
    const std::vector<bool> none(static_cast<std::size_t>(m.parameter_count()), false);
    const shape::Structure s = shape::internal::BuildStructure(m, job.model.parameters, none, job.structure, nullptr);
    double named = 0;
    for (const auto& c : s.constraints) named += static_cast<double>(c.terms.size());
    if (static_cast<double>(s.constraints.size()) * std::min<double>(named, static_cast<double>(s.entries.size())) > kMaxConstraintCells) {
      model.Fail("too many equalities for the dense elimination (" + std::to_string(s.constraints.size()) + ")",
                 ErrorCode::kTooLarge);
    }
    shape::internal::CheckConsistency(s, job.options.pivot_tolerance);
  } else {
    shape::internal::CheckJacobianSize(m, model.path());
  }
  return job;
}

std::string Treatment(shape::RowTreatment t) {
  return t == shape::RowTreatment::kKinematicEmbedded ? "kinematic_embedded" : "counted";
}

Json Entry(const shape::Structure& s, int e) {
  const auto& [r, c] = s.entries[static_cast<std::size_t>(e)];
  return Json::array({r + 1, c + 1});
}

Json RowsJson(const shape::Structure& s, const shape::ShapeabilityReport& rep,
              const shape::internal::JacobianDiagnostics* dg) {
  Json rows = Json::array();
  for (int i = 0; i < s.states; ++i) {
    const auto& info = s.rows[static_cast<std::size_t>(i)];
    const auto& rc = rep.rows[static_cast<std::size_t>(i)];
    Json row = {{"row", i + 1},
                {"state", info.name},
                {"treatment", Treatment(info.treatment)},
                {"entries", rc.entries},
                {"within_row_constraints", rc.within_row_rank},
                {"free_parameters", rc.free_parameters},
                {"associated_constraints", rc.associated},
                {"free_after_association", rc.free_after_association}};
    if (info.treatment == shape::RowTreatment::kKinematicEmbedded) {
      row["derived_from"] = s.rows[static_cast<std::size_t>(info.derived_from)].name;
      row["note"] = "no parameters; satisfied by the eigenvector (x_i = c x_j / lambda), not counted";
    }
    if (dg != nullptr) row["jacobian_rank"] = dg->row_rank[static_cast<std::size_t>(i)];
    rows.push_back(row);
  }
  return rows;
}

Json AssociationJson(const shape::Structure& s, const shape::ShapeabilityReport& rep) {
  Json out = Json::array();
  for (const auto& a : rep.association) {
    const auto& c = s.constraints[static_cast<std::size_t>(a.constraint)];
    Json rows = Json::array();
    for (int r : a.rows) rows.push_back(r + 1);
    Json j = {{"constraint", a.constraint}, {"rows", rows}, {"redundant", a.redundant},
              {"cross_row", a.rows.size() > 1}};
    if (!c.label.empty()) j["path"] = c.label;
    if (s.source == "jacobian") {
      Json terms = Json::array();
      for (const auto& [e, coef] : c.terms) terms.push_back({Entry(s, e)[0], Entry(s, e)[1], coef});
      j["terms"] = terms;
    }
    j["row"] = a.row >= 0 ? Json(a.row + 1) : Json();
    j["pivot_entry"] = a.pivot_entry >= 0 ? Entry(s, a.pivot_entry) : Json();
    const int w = rep.association_as_written[static_cast<std::size_t>(a.constraint)];
    j["row_as_written"] = w >= 0 ? Json(w + 1) : Json();
    out.push_back(j);
  }
  return out;
}

Json Verdict(int q, int delta) { return shape::Shapeable(q, delta) ? "shapeable" : "unshapeable"; }

Json JacobianJson(const shape::internal::JacobianDiagnostics& dg, const std::string& point) {
  return {{"point", point},
          {"rank", dg.rank},
          {"parameters", dg.parameters_used},
          {"sigma_max", dg.sigma_max},
          {"sigma_last_kept_relative", dg.sigma_last_kept},
          {"sigma_first_dropped_relative", dg.sigma_first_dropped}};
}

Json RangeJson(const ShapeabilityJob& job, int delta, JobContext& ctx) {
  const models::PlantModel& m = *job.model.model;
  const auto active = shape::internal::ActiveBounds(job.range.design, job.range.lower, job.range.upper, job.range.tolerance);
  std::vector<bool> none(static_cast<std::size_t>(m.parameter_count()), false), held = none;
  Json list = Json::array();
  for (const auto& a : active) {
    held[static_cast<std::size_t>(a.parameter)] = true;
    list.push_back({{"parameter", m.parameters()[static_cast<std::size_t>(a.parameter)].name},
                    {"bound", a.upper ? "upper" : "lower"},
                    {"value", a.value},
                    {"limit", a.limit}});
  }
  shape::internal::JacobianDiagnostics d_all, d_held;
  const shape::Structure s_all = shape::internal::BuildStructure(m, job.range.design, none, job.structure, &d_all);
  ctx.CheckStop();
  const shape::Structure s_held = shape::internal::BuildStructure(m, job.range.design, held, job.structure, &d_held);
  const shape::ShapeabilityReport at_design = shape::Shapeability(s_all, job.options);
  const shape::ShapeabilityReport effective = shape::Shapeability(s_held, job.options);
  Json out = {{"active_bounds", list},
              {"delta_at_design", at_design.delta},
              {"effective", effective.delta},
              {"interval", Json::array({0, delta})},
              {"rows", RowsJson(s_held, effective, s_held.source == "jacobian" ? &d_held : nullptr)},
              {"note", "active bounds hold their parameters fixed (Corollary 1); effective shapeability in [0, delta]"}};
  if (s_held.source == "jacobian") out["jacobian"] = JacobianJson(d_held, "design");
  if (job.eigenstates >= 0) out["verdict"] = Verdict(job.eigenstates, effective.delta);
  return out;
}

Json Run(const ShapeabilityJob& job, JobContext& ctx) {
  const models::PlantModel& m = *job.model.model;
  const bool affine = dynamic_cast<const models::AffineModel*>(&m) != nullptr;
  const Eigen::VectorXd point = affine ? job.model.parameters
                                       : shape::internal::GenericPoint(m, job.model.parameters, ctx.options().seed);
  const std::vector<bool> none(static_cast<std::size_t>(m.parameter_count()), false);
  shape::internal::JacobianDiagnostics dg;
  ctx.Progress(0.1, "structure");
  const shape::Structure s = shape::internal::BuildStructure(m, point, none, job.structure, &dg);
  ctx.CheckStop();
  ctx.Progress(0.4, "association");
  const shape::ShapeabilityReport rep = shape::Shapeability(s, job.options);
  Json out = {{"delta", rep.delta},
              {"delta_as_written", rep.delta_as_written},
              {"structure",
               {{"source", s.source},
                {"states", s.states},
                {"non_fixed_entries", s.entries.size()},
                {"constraints", s.constraints.size()},
                {"rank", rep.rank},
                {"cross_row_rank", rep.cross_row}}},
              {"rows", RowsJson(s, rep, affine ? nullptr : &dg)},
              {"association", AssociationJson(s, rep)},
              {"statistics", {{"augmenting_paths", rep.augmentations}}}};
  Json bottleneck = Json::array();
  for (int r : rep.bottleneck_rows) bottleneck.push_back(r + 1);
  out["bottleneck_rows"] = bottleneck;
  if (!affine) out["jacobian"] = JacobianJson(dg, "generic");
  if (job.eigenstates >= 0) {
    out["eigenstates"] = job.eigenstates;
    out["verdict"] = Verdict(job.eigenstates, rep.delta);
  }
  if (job.has_range) {
    ctx.Progress(0.7, "range");
    out["range"] = RangeJson(job, rep.delta, ctx);
  }
  return out;
}

}  // namespace

JobKind ShapeabilityKind() {
  JobKind k;
  k.name = "shapeability";
  k.summary = "structure of A~ -> degree of shapeability (eq. 112-113), association, range (app. F-G)";
  k.validate = [](const Reader& spec) { ReadJob(spec); };
  k.run = [](const Reader& spec, JobContext& ctx) { return Run(ReadJob(spec), ctx); };
  return k;
}

}  // namespace modeshaper::internal
