// The `structure` block of a design (simulate, realize results): classes of A~'s entries
// against the model API, and whether fixed / free / tied entries really behave that way when
// the parameters change.
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "modeshaper/assign/factorize.h"
#include "modeshaper/models/plant_model.h"
#include "test_util.h"

namespace modeshaper::models {
namespace {

ModelInstance Make(const Json& j) { return ReadModel(Reader(j, "/spec/model")); }

// A second design: physical parameters scaled inside their limits, gains random.
Eigen::VectorXd OtherParameters(const PlantModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.6, 1.6), g(-0.5, 0.5);
  Eigen::VectorXd p = m.DefaultParameters();
  for (int i = 0; i < m.parameter_count(); ++i)
    p(i) = m.parameters()[static_cast<std::size_t>(i)].kind == ParameterKind::kGain ? g(rng) : p(i) * u(rng);
  return p;
}

int Row(const Json& entry) { return entry[0].get<int>() - 1; }
int Col(const Json& entry) { return entry[1].get<int>() - 1; }

// sum coef * A(row, col) - rhs over an equality's terms.
double Miss(const Json& eq, const Eigen::MatrixXd& a) {
  double s = -eq["rhs"].get<double>();
  for (const auto& t : eq["terms"]) s += t[2].get<double>() * a(t[0].get<int>() - 1, t[1].get<int>() - 1);
  return s;
}

struct Counts {
  int fixed = 0, free = 0, tied = 0;
};

// Checks one model's structure at its default design p1 against the model API and a second
// design p2; fills in the class counts so callers can assert the case is not trivial.
void CheckStructure(const Json& spec, Counts* out) {
  SCOPED_TRACE(spec.dump());
  ModelInstance mi = Make(spec);
  const PlantModel& m = *mi.model;
  const int n = m.states();
  const Eigen::VectorXd p1 = mi.parameters, p2 = OtherParameters(m, 7);
  const Eigen::MatrixXd a1 = m.ClosedLoop(p1), a2 = m.ClosedLoop(p2);
  const Json s = ModelStructureJson(m, p1);
  Counts& c = *out;

  // Layout: states and input columns come from the model, 1-based.
  EXPECT_EQ(s["states"].size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(s["states"][i]["index"], i + 1);
    EXPECT_EQ(s["states"][i]["name"], m.state_info()[static_cast<std::size_t>(i)].name);
    EXPECT_EQ(s["states"][i]["unit"], m.state_info()[static_cast<std::size_t>(i)].unit);
  }
  EXPECT_EQ(s["inputs"].size(), static_cast<std::size_t>(m.inputs()));
  for (const auto& in : s["inputs"]) EXPECT_FALSE(in["unit"].get<std::string>().empty()) << in.dump();

  // Classes agree with FreeEntries(): fixed exactly where no parameter moves the entry.
  ASSERT_TRUE(s["ties"]["computed"].get<bool>()) << s["ties"].dump();
  ASSERT_EQ(s["classes"]["rows"], n);
  ASSERT_EQ(s["classes"]["cols"], n);
  const auto free_entries = m.FreeEntries();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const std::string cls = s["classes"]["data"][static_cast<std::size_t>(i * n + j)];
      EXPECT_EQ(cls == "fixed", !free_entries(i, j)) << "entry (" << i + 1 << ", " << j + 1 << ") is " << cls;
      if (cls == "fixed") ++c.fixed;
      else if (cls == "free") ++c.free;
      else if (cls == "tied") ++c.tied;
      else ADD_FAILURE() << cls;
    }
  }
  EXPECT_EQ(s["counts"]["fixed"], c.fixed);
  EXPECT_EQ(s["counts"]["free"], c.free);
  EXPECT_EQ(s["counts"]["tied"], c.tied);

  // Fixed: the reported value is A~ there, at both designs.
  ASSERT_EQ(s["fixed"].size(), static_cast<std::size_t>(c.fixed));
  for (const auto& f : s["fixed"]) {
    const double v = f["value"];
    EXPECT_EQ(v, a1(Row(f["entry"]), Col(f["entry"]))) << f.dump();
    EXPECT_EQ(v, a2(Row(f["entry"]), Col(f["entry"]))) << f.dump();
  }
  // Free (and tied): the entry moves between the designs.
  ASSERT_EQ(s["free"].size(), static_cast<std::size_t>(c.free));
  for (const auto& f : s["free"]) EXPECT_NE(a1(Row(f), Col(f)), a2(Row(f), Col(f))) << f.dump();

  // Tied: one per independent equality; the equality count is the model's own equalities()
  // (affine ties) plus the dependencies among the entries' derivatives, as factorize sees them.
  const assign::AffineStructure ref = assign::StructureFromModel(m, p1, "/spec/model");
  EXPECT_EQ(s["equalities"].size(), static_cast<std::size_t>(ref.equality.rows()));
  EXPECT_GE(static_cast<std::size_t>(ref.equality.rows()), m.equalities().size());
  ASSERT_EQ(s["tied"].size(), static_cast<std::size_t>(c.tied));
  ASSERT_EQ(s["tied"].size(), s["equalities"].size());
  const Eigen::MatrixXd jac1 = Eigen::MatrixXd(m.Differentiate(p1).jacobian);
  const bool linearised = s["linearised"];
  std::set<std::pair<int, int>> tied_entries;
  for (std::size_t k = 0; k < s["tied"].size(); ++k) {
    const Json& t = s["tied"][k];
    const Json& eq = s["equalities"][t["equality"].get<std::size_t>() - 1];
    const int r = Row(t["entry"]), col = Col(t["entry"]);
    tied_entries.insert({r, col});
    EXPECT_EQ(s["classes"]["data"][static_cast<std::size_t>(r * n + col)], "tied");
    EXPECT_NE(a1(r, col), a2(r, col)) << t.dump();
    // a(entry) = offset + sum factor * a(other) reproduces A~ at the design it was read at.
    double v = t["offset"];
    for (const auto& o : t["on"]) {
      v += o[2].get<double>() * a1(o[0].get<int>() - 1, o[1].get<int>() - 1);
      EXPECT_EQ(s["classes"]["data"][static_cast<std::size_t>((o[0].get<int>() - 1) * n + o[1].get<int>() - 1)], "free")
          << "a tied entry depends only on free entries: " << t.dump();
    }
    const double scale = 1.0 + a1.cwiseAbs().maxCoeff();
    EXPECT_NEAR(v, a1(r, col), 1e-9 * scale) << t.dump();
    EXPECT_NEAR(Miss(eq, a1), 0.0, 1e-9 * scale) << eq.dump();
    // The entries move together: no parameter changes the combination (first order), and
    // where the tie is linear it also holds exactly at the other design.
    for (int q = 0; q < m.parameter_count(); ++q) {
      double d = 0;
      for (const auto& term : eq["terms"]) d += term[2].get<double>() * jac1((term[0].get<int>() - 1) * n + term[1].get<int>() - 1, q);
      EXPECT_NEAR(d, 0.0, 1e-9 * (1.0 + jac1.col(q).cwiseAbs().maxCoeff())) << "parameter " << q << " " << eq.dump();
    }
    if (!linearised) {
      EXPECT_NEAR(Miss(eq, a2), 0.0, 1e-9 * (1.0 + a2.cwiseAbs().maxCoeff())) << eq.dump();
    }
  }
  EXPECT_EQ(tied_entries.size(), s["tied"].size()) << "each tied entry is solved for once";
}

Counts ExpectStructureIsHonest(const Json& spec) {
  Counts c;
  CheckStructure(spec, &c);
  return c;
}

TEST(ModelStructure, CavityChainEntriesAreClassedAsTheModelMovesThem) {
  const Counts c = ExpectStructureIsHonest({{"type", "cavity_chain"}, {"cavities", 4}, {"pumped", {1, 3}}});
  // Tridiagonal physics; pumped rows are dense through the gains.
  EXPECT_GT(c.fixed, 0);
  EXPECT_GT(c.free, 0);
}

TEST(ModelStructure, MassChainTiesTheRowsOfUnforcedMasses) {
  const Counts c = ExpectStructureIsHonest({{"type", "mass_chain"}, {"masses", 3}, {"actuated", {1}},
                                            {"parameters", {{"k2", 1.5}, {"c1", 0.1}, {"c2", 0.3}, {"c3", 0.2}}}});
  // Masses 2 and 3 carry no force: each of their rows' springs and dampers sum to zero
  // (4 linear ties), and c3/m2 : k3/m2 = c3/m3 : k3/m3 couples rows 2 and 3 (a nonlinear
  // tie, held locally: the structure says linearised).
  EXPECT_EQ(c.tied, 5);
  EXPECT_EQ(c.fixed + c.free + c.tied, 36);
}

TEST(ModelStructure, PendulumChainKinematicRowsAndUndampedVelocityBlockAreFixed) {
  const Counts c = ExpectStructureIsHonest({{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}});
  EXPECT_GE(c.fixed, 18);  // the kinematic identity rows
  ExpectStructureIsHonest({{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {2}}, {"dampers", true},
                           {"actuation", "joint"}});
}

TEST(ModelStructure, SinglePendulumHasAFixedKinematicRow) {
  const Counts c = ExpectStructureIsHonest({{"type", "single_pendulum"}});
  EXPECT_EQ(c.fixed, 2);
  EXPECT_EQ(c.free + c.tied, 2);
  ExpectStructureIsHonest({{"type", "single_pendulum"}, {"actuated", false}});
}

TEST(ModelStructure, AffineEqualitiesAreReportedWithTheirSpecPointers) {
  const Json spec = {{"type", "affine"},
                     {"a0", {{"rows", 2}, {"cols", 2}, {"data", {0.0, 1.0, -2.0, -0.5}}}},
                     {"free", {{2, 1}, {2, 2}}},
                     {"equalities", {{{"terms", {{2, 1, 1.0}, {2, 2, -4.0}}}, {"rhs", 0.0}}}}};
  ModelInstance mi = Make(spec);
  const Json s = ModelStructureJson(*mi.model, mi.parameters);
  ASSERT_EQ(s["tied"].size(), 1u);
  EXPECT_EQ(s["tied"][0]["entry"], Json::array({2, 1}));
  EXPECT_EQ(s["tied"][0]["on"][0][0], 2);
  EXPECT_EQ(s["tied"][0]["on"][0][1], 2);
  EXPECT_DOUBLE_EQ(s["tied"][0]["on"][0][2].get<double>(), 4.0);
  EXPECT_EQ(s["equalities"][0]["sources"], Json::array({"/spec/model/equalities/0"}));
  EXPECT_EQ(s["free"], Json::array({Json::array({2, 2})}));
  EXPECT_EQ(s["counts"]["fixed"], 2);
}

TEST(ModelStructure, LargeModelsSaySoInsteadOfAnalysingTies) {
  // 120 states: 14 400 entries x 300 parameters is above the dense limit.
  ModelInstance mi = Make({{"type", "mass_chain"}, {"masses", 60}, {"actuated", {1}}});
  const Json s = ModelStructureJson(*mi.model, mi.parameters);
  EXPECT_FALSE(s["ties"]["computed"].get<bool>());
  EXPECT_FALSE(s["ties"]["reason"].get<std::string>().empty());
  EXPECT_EQ(s["counts"]["tied"], 0);
  EXPECT_EQ(s["counts"]["fixed"].get<int>() + s["counts"]["free"].get<int>(), 120 * 120);
  // 60 states, 3 600 entries x 240 parameters: the elimination over its 1 568 equalities took
  // 8 s in simulate, so it is above the limit too.
  ModelInstance pendulum = Make({{"type", "pendulum_chain"}, {"links", 30}, {"actuated", {1, 2}}});
  const Json p = ModelStructureJson(*pendulum.model, pendulum.parameters);
  EXPECT_FALSE(p["ties"]["computed"].get<bool>());
  EXPECT_EQ(p["counts"]["fixed"].get<int>() + p["counts"]["free"].get<int>(), 60 * 60);
}

TEST(ModelStructure, SimulateAndRealizeResultsCarryIt) {
  const Json model = {{"type", "mass_chain"}, {"masses", 2}, {"actuated", {1, 2}}};
  const Json sim = testing::Run({{"kind", "simulate"},
                                 {"spec", {{"model", model}, {"duration", 1.0}, {"sample_rate", 10.0}}}});
  ASSERT_TRUE(sim.contains("result")) << sim.dump(2);
  ModelInstance mi = Make(model);
  EXPECT_EQ(sim["result"]["model"]["structure"], ModelStructureJson(*mi.model, mi.parameters));

  const Json target = ToJson(mi.model->ClosedLoop(OtherParameters(*mi.model, 3)));
  const Json real = testing::Run({{"kind", "realize"}, {"spec", {{"model", model}, {"a_tilde", target}}}});
  ASSERT_TRUE(real.contains("result")) << real.dump(2);
  const Json& design = real["result"]["design"];
  ASSERT_TRUE(design.contains("structure")) << design.dump(2);
  Eigen::VectorXd p(mi.model->parameter_count());
  for (int i = 0; i < mi.model->parameter_count(); ++i)
    p(i) = design["parameters"][mi.model->parameters()[static_cast<std::size_t>(i)].name].get<double>();
  EXPECT_EQ(design["structure"], ModelStructureJson(*mi.model, p));
}

}  // namespace
}  // namespace modeshaper::models
