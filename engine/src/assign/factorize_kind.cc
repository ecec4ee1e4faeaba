// The `factorize` job kind: JSON <-> DualDomainProblem / FactorizeReport.
#include "core/kinds.h"
#include "modeshaper/assign/factorize.h"
#include "modeshaper/job.h"
#include "modeshaper/models/plant_model.h"

namespace modeshaper::internal {
namespace {

using assign::DualDomainProblem;
using assign::FactorizeOptions;
using assign::LinearSolver;
using assign::Magnitudes;

struct Parsed {
  models::ModelInstance model;
  DualDomainProblem problem;
  FactorizeOptions options;
};

FactorizeOptions ReadOptions(const Reader& spec) {
  FactorizeOptions o;
  auto s = spec.Find("solver");
  if (!s) return o;
  s->OnlyKeys({"fill", "linear_solver", "max_iterations", "step_tolerance", "residual_tolerance", "rank_tolerance",
               "line_search", "levenberg_marquardt", "dense_limit"});
  const std::string ls = s->String("linear_solver", "auto");
  if (ls == "auto") o.linear_solver = LinearSolver::kAuto;
  else if (ls == "dense_qr") o.linear_solver = LinearSolver::kDenseQr;
  else if (ls == "sparse_lu") o.linear_solver = LinearSolver::kSparseLu;
  else if (ls == "sparse_qr") o.linear_solver = LinearSolver::kSparseQr;
  else s->At("linear_solver").Fail("= '" + ls + "': must be auto, dense_qr, sparse_lu or sparse_qr");
  const std::string fill = s->String("fill", "rank_aware");
  if (fill == "rank_aware") o.fill = assign::Fill::kRankAware;
  else if (fill == "literal") o.fill = assign::Fill::kLiteral;
  else s->At("fill").Fail("= '" + fill + "': must be rank_aware or literal");
  o.max_iterations = static_cast<int>(s->IntegerIn("max_iterations", 1, 100000, o.max_iterations));
  o.step_tolerance = s->Number("step_tolerance", o.step_tolerance);
  o.residual_tolerance = s->Number("residual_tolerance", o.residual_tolerance);
  o.rank_tolerance = s->Number("rank_tolerance", o.rank_tolerance);
  o.line_search = s->Bool("line_search", o.line_search);
  o.levenberg_marquardt = s->Bool("levenberg_marquardt", o.levenberg_marquardt);
  o.dense_limit = static_cast<int>(s->IntegerIn("dense_limit", 0, 1000000, o.dense_limit));
  std::string why;
  if (!o.IsValid(&why)) {
    const std::string field = why.substr(0, why.find(' '));
    s->At(field).Fail(why);
  }
  return o;
}

Parsed Read(const Reader& spec) {
  spec.OnlyKeys({"model", "eigenvalues", "eigenvectors", "magnitudes", "initial_a", "solver"});
  Parsed p;
  Reader model = spec.At("model");
  p.model = models::ReadModel(model);
  p.options = ReadOptions(spec);
  const int n = p.model.model->states();
  Reader ev = spec.At("eigenvalues");
  p.problem.eigenvalues = ev.ComplexVector();
  Reader x = spec.At("eigenvectors");
  p.problem.eigenvectors = x.ComplexMatrix();
  if (auto m = spec.Find("magnitudes")) {
    if (m->json().is_string()) {
      const std::string s = m->String();
      if (s == "unit") p.problem.magnitudes = Magnitudes::kUnit;
      else if (s == "free") p.problem.magnitudes = Magnitudes::kFree;
      else m->Fail("= '" + s + "': must be 'unit', 'free' or an array of N/2 positive numbers");
    } else {
      p.problem.magnitudes = Magnitudes::kGiven;
      p.problem.gamma = m->Vector();
    }
  }
  if (auto a = spec.Find("initial_a")) {
    p.problem.initial_a = a->Matrix();
    if (p.problem.initial_a.rows() != n || p.problem.initial_a.cols() != n)
      a->Fail("must be N x N = " + std::to_string(n) + " x " + std::to_string(n));
    if (!p.problem.initial_a.allFinite()) a->Fail("not finite", ErrorCode::kNonFinite);
  }
  p.problem.structure = assign::StructureFromModel(*p.model.model, p.model.parameters, spec.path() + "/model");
  assign::CheckProblem(p.problem);
  return p;
}

Json Elements(const std::vector<assign::EigenvectorElement>& list, const models::PlantModel& m) {
  Json out = Json::array();
  for (const auto& e : list) {
    out.push_back({{"eigenvector", e.mode + 1},
                   {"state", e.state + 1},
                   {"state_name", m.state_info()[static_cast<std::size_t>(e.state)].name},
                   {"part", e.imag ? "imag" : "real"},
                   {"value", e.value}});
  }
  return out;
}

Json ResultJson(const Parsed& p, const assign::FactorizeReport& r) {
  Json history = Json::array();
  for (const auto& it : r.iterations)
    history.push_back({{"iteration", it.iteration},
                       {"residual", it.residual},
                       {"step", it.step},
                       {"alpha", it.alpha},
                       {"method", it.levenberg_marquardt ? "levenberg_marquardt" : "newton"},
                       {"mu", it.mu}});
  Json computed = Json::array();
  for (Eigen::Index k = 0; k < r.computed_eigenvalues.size(); ++k) computed.push_back(ToJson(r.computed_eigenvalues(k)));
  Json out = {
      {"status", ToString(r.status)},
      {"message", r.message},
      {"states", p.problem.structure.n},
      {"a_tilde", ToJson(r.a)},
      {"eigenvectors", ToJson(r.eigenvectors)},
      {"magnitudes", ToJson(r.gamma)},
      {"counts",
       {{"unknowns_total", r.unknowns_total},
        {"direct", r.direct},
        {"solved_unknowns", r.solved_unknowns},
        {"equations", r.equations},
        {"free_entries", r.free_entries},
        {"equalities", r.equalities},
        {"redundant_equalities", p.problem.structure.redundant},
        {"assigned_elements", r.assigned.size() + r.augmented.size()}}},
      {"assigned", Elements(r.assigned, *p.model.model)},
      {"implied", Elements(r.implied, *p.model.model)},
      {"augmented", Elements(r.augmented, *p.model.model)},
      {"rank",
       {{"rank", r.jacobian_rank},
        {"columns", r.jacobian_cols},
        {"tolerance", r.rank_tolerance_used},
        {"method", "spqr"},
        {"fill_pivoted", r.fill_pivoted}}},
      {"solver",
       {{"linear_solver_given", r.linear_solver_given},
        {"linear_solver_used", r.linear_solver_used},
        {"iterations", r.iterations.size()},
        {"history", history},
        {"globalisation",
         {{"levenberg_marquardt", p.options.levenberg_marquardt},
          {"newton_steps", r.newton_steps},
          {"levenberg_marquardt_steps", r.lm_steps},
          {"rejected_steps", r.lm_rejected},
          {"switches_to_levenberg_marquardt", r.switches_to_lm}}},
        {"residual", r.residual},
        {"step_tolerance", p.options.step_tolerance}}},
      {"verification",
       {{"method", "Eigen::EigenSolver on the returned A~"},
        {"eigenvalues", computed},
        {"eigenvalue_error", r.eigenvalue_error},
        {"assigned_element_error", r.assigned_element_error},
        {"target_match", ToJson(r.target_match)}}},
      {"structure_linearised", r.structure_linearised},
      {"timing", {{"selection_s", r.seconds_selection}, {"newton_s", r.seconds_newton}}},
  };
  if (r.jacobian_rank_at_solution >= 0) out["rank"]["rank_at_solution"] = r.jacobian_rank_at_solution;
  if (r.structure_linearised) {
    out["note"] = "the model's entries are coupled nonlinearly; factorize used their linear dependencies at the "
                  "given parameters, so realize may find A~ only approximately";
  }
  return out;
}

}  // namespace

JobKind FactorizeKind() {
  JobKind k;
  k.name = "factorize";
  k.summary = "A~ structure + eigenvalues + ranked eigenvectors -> A~ by Dual-Domain Eigenstate Factorization (ch. V)";
  k.validate = [](const Reader& spec) { Read(spec); };
  k.run = [](const Reader& spec, JobContext& ctx) {
    Parsed p = Read(spec);
    ctx.Progress(0.1, "structure");
    const assign::FactorizeReport r = assign::Factorize(p.problem, p.options, &ctx);
    return ResultJson(p, r);
  };
  return k;
}

}  // namespace modeshaper::internal
