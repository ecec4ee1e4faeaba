#include "modeshaper/assign/case_studies.h"

#include <algorithm>
#include <numbers>
#include <random>

#include "modeshaper/assignment.h"

namespace modeshaper::assign {
namespace {

models::ModelInstance MassChainModel(int masses, const std::vector<int>& actuated) {
  Json j = {{"type", "mass_chain"}, {"masses", masses}, {"actuated", actuated}};
  return models::ReadModel(Reader(j, "/spec/model"));
}

// The chain's entry pattern with its exact linear ties only: on an unforced mass the damper
// entries and the spring entries of its row each sum to zero (its internal forces cancel at
// rest). The ratio couplings between neighbouring rows (through shared springs and masses)
// are nonlinear and left out, so the structure is a relaxation that contains A~_true.
AffineStructure ChainStructure(const models::PlantModel& m, const Eigen::MatrixXd& a_true, int masses) {
  AffineStructure s;
  s.n = m.states();
  s.values = a_true;
  const auto free = m.FreeEntries();
  for (int i = 0; i < s.n; ++i)
    for (int j = 0; j < s.n; ++j)
      if (free(i, j)) s.free.push_back(i * s.n + j);
  const Eigen::MatrixXd b = m.InputMatrix(m.DefaultParameters());
  std::vector<std::pair<int, int>> rows;  // (row, half)
  for (int i = 0; i < masses; ++i)
    if (b.row(i).isZero()) rows.emplace_back(i, 0), rows.emplace_back(i, 1);
  s.equality = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(s.free.size()));
  s.rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t q = 0; q < rows.size(); ++q) {
    for (std::size_t f = 0; f < s.free.size(); ++f) {
      const int i = s.free[f] / s.n, j = s.free[f] % s.n;
      if (i == rows[q].first && (j >= masses) == (rows[q].second == 1)) s.equality(static_cast<Eigen::Index>(q), static_cast<Eigen::Index>(f)) = 1.0;
    }
    s.labels.push_back("row " + std::to_string(rows[q].first + 1) + (rows[q].second ? " spring" : " damper") + " sum");
  }
  return s;
}

}  // namespace

ThreeMassCase ChapterFiveThreeMass() {
  ThreeMassCase c;
  c.spec.period = 3 * std::numbers::pi;
  c.spec.zeta = 1e-4;
  c.spec.completion = spec::Completion::kMechanical;
  c.spec.velocity_first = true;  // app. E state order [x1_dot .. x3_dot, x1 .. x3]
  const double phases[3] = {0.0, 0.1 * std::numbers::pi, 0.4 * std::numbers::pi};
  for (int i = 0; i < 3; ++i) {
    spec::Trajectory t;
    t.name = "x" + std::to_string(i + 1);
    t.waveform = spec::Waveform{spec::WaveformType::kSquare, 0.1, 0.3, phases[i], 0.0};
    c.spec.trajectories.push_back(t);
  }
  c.spec.input_matrix = Eigen::MatrixXd::Zero(6, 2);
  c.spec.input_matrix(0, 0) = 1.0;
  c.spec.input_matrix(2, 1) = 1.0;
  c.specified = spec::Specify(c.spec);
  c.model = MassChainModel(3, {1, 3});
  c.problem.structure = StructureFromModel(*c.model.model, c.model.parameters, "/spec/model");
  c.problem.eigenvalues = c.specified.lambda;
  c.problem.eigenvectors = c.specified.x;
  c.problem.magnitudes = Magnitudes::kFree;
  c.problem.initial_a = c.specified.a;
  return c;
}

KnownMassChain RandomMassChain(int states, std::uint64_t seed) {
  KnownMassChain c;
  const int masses = states / 2;
  c.model = MassChainModel(masses, masses > 1 ? std::vector<int>{1, masses} : std::vector<int>{1});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> mass(0.5, 2.0), spring(0.5, 2.0), damper(0.01, 0.05), gain(-0.3, 0.3);
  const auto& params = c.model.model->parameters();
  Eigen::VectorXd p = c.model.parameters;
  // Redraw until every mode oscillates (N/2 conjugate pairs, none overdamped).
  for (bool oscillatory = false; !oscillatory;) {
    for (int i = 0; i < static_cast<int>(params.size()); ++i) {
      const std::string& name = params[static_cast<std::size_t>(i)].name;
      if (name[0] == 'm') p(i) = mass(rng);
      else if (name[0] == 'k') p(i) = spring(rng);
      else if (name[0] == 'c') p(i) = damper(rng);
      else p(i) = gain(rng);
    }
    const Eigen::VectorXcd ev = c.model.model->ClosedLoop(p).eigenvalues();
    oscillatory = (ev.imag().array() > 1e-6).count() == masses;
  }
  c.true_parameters = p;
  c.true_a = c.model.model->ClosedLoop(p);
  c.problem.structure = ChainStructure(*c.model.model, c.true_a, masses);
  Eigen::EigenSolver<Eigen::MatrixXd> es(c.true_a);
  // One of each conjugate pair (Im > 0), slowest first: the rank order of the targets.
  std::vector<Eigen::Index> upper;
  for (Eigen::Index k = 0; k < es.eigenvalues().size(); ++k)
    if (es.eigenvalues()(k).imag() > 0) upper.push_back(k);
  std::sort(upper.begin(), upper.end(), [&](auto a, auto b) { return es.eigenvalues()(a).imag() < es.eigenvalues()(b).imag(); });
  const auto h = static_cast<Eigen::Index>(upper.size());
  c.problem.eigenvalues.resize(h);
  c.problem.eigenvectors.resize(states, h);
  for (Eigen::Index k = 0; k < h; ++k) {
    c.problem.eigenvalues(k) = es.eigenvalues()(upper[static_cast<std::size_t>(k)]);
    c.problem.eigenvectors.col(k) = es.eigenvectors().col(upper[static_cast<std::size_t>(k)]);
  }
  c.problem.magnitudes = Magnitudes::kUnit;
  c.problem.initial_a = c.model.model->ClosedLoop(c.model.parameters);
  return c;
}

}  // namespace modeshaper::assign
