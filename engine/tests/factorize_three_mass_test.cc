// The thesis' chapter V case study (three masses, forces on masses 1 and 3) through factorize.
#include <gtest/gtest.h>

#include "modeshaper/assign/case_studies.h"
#include "modeshaper/sim/lti.h"

namespace modeshaper::assign {
namespace {

TEST(ThreeMass, AssignsSixteenEigenvectorElementsAsTheThesisCounts) {
  const ThreeMassCase c = ChapterFiveThreeMass();
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_EQ(r.assigned.size(), 16u);
  EXPECT_TRUE(r.augmented.empty());
  EXPECT_EQ(r.jacobian_rank, r.jacobian_cols);
  EXPECT_EQ(r.unknowns_total, 84);
  EXPECT_EQ(r.free_entries, 18);
  EXPECT_EQ(r.equalities, 2);
  // Eigenvectors 1 and 2 completely (their real parts; the kinematic rows imply the rest),
  // and the first four elements of eigenvector 3: the thesis drops mode 3's last two.
  for (std::size_t k = 0; k < 16; ++k) {
    EXPECT_EQ(r.assigned[k].mode, static_cast<int>(k / 6));
    EXPECT_EQ(r.assigned[k].state, static_cast<int>(k % 6));
    EXPECT_FALSE(r.assigned[k].imag);
  }
  EXPECT_LT(r.eigenvalue_error, 1e-10);
  EXPECT_LT(r.assigned_element_error, 1e-9);
  EXPECT_LT(r.residual, 1e-10);
  // The structure of app. E holds: kinematic rows, and the unforced mass 2's row sums.
  EXPECT_TRUE(r.a.bottomRows(3).leftCols(3).isIdentity(0.0));
  EXPECT_TRUE(r.a.bottomRightCorner(3, 3).isZero(0.0));
  EXPECT_NEAR(r.a.row(1).head(3).sum(), 0.0, 1e-12);
  EXPECT_NEAR(r.a.row(1).tail(3).sum(), 0.0, 1e-12);
  EXPECT_GT(r.target_match(0), 1 - 1e-9);
  EXPECT_GT(r.target_match(1), 1 - 1e-9);
}

TEST(ThreeMass, UnitMagnitudesLeaveThirteenElementsToAssign) {
  ThreeMassCase c = ChapterFiveThreeMass();
  c.problem.magnitudes = Magnitudes::kUnit;
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_EQ(r.assigned.size(), 13u);
  EXPECT_LT(r.eigenvalue_error, 1e-10);
  EXPECT_NEAR(r.gamma.norm(), std::sqrt(3.0), 1e-12);
}

TEST(DualDomain, AugmentsRankWhenJacobianIsDeficient) {
  const ThreeMassCase c = ChapterFiveThreeMass();
  FactorizeOptions literal;
  literal.fill = Fill::kLiteral;
  const FactorizeReport lit = Factorize(c.problem, literal);
  const FactorizeReport aware = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(lit.status, SolveStatus::kConverged) << lit.message;
  // The literal fill assigns velocity and position elements of mode 1 alike; the kinematic
  // rows then leave six equations without unknowns and SPQR finds the deficiency.
  EXPECT_EQ(lit.assigned.size(), 16u);
  EXPECT_EQ(lit.augmented.size(), 6u);
  EXPECT_EQ(lit.jacobian_rank, lit.jacobian_cols);
  EXPECT_GT(lit.equations, lit.solved_unknowns);
  EXPECT_LT((lit.a - aware.a).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(ThreeMass, DenseAndSparseSolversAgree) {
  const ThreeMassCase c = ChapterFiveThreeMass();
  FactorizeOptions dense, lu, qr;
  dense.linear_solver = LinearSolver::kDenseQr;
  lu.linear_solver = LinearSolver::kSparseLu;
  qr.linear_solver = LinearSolver::kSparseQr;
  const FactorizeReport a = Factorize(c.problem, dense), b = Factorize(c.problem, lu), q = Factorize(c.problem, qr);
  EXPECT_EQ(a.linear_solver_used, "dense_qr");
  EXPECT_EQ(b.linear_solver_used, "sparse_lu");
  EXPECT_EQ(q.linear_solver_used, "sparse_qr");
  EXPECT_LT((a.a - b.a).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.a - q.a).cwiseAbs().maxCoeff(), 1e-9);
}

// eq. 52 for the plant actually built: per harmonic n, U_n = argmin |(j n w I - A)^-1 B U - F_n|.
sim::SinusoidalInput RedesignedForcing(const Eigen::MatrixXd& a, const ThreeMassCase& c) {
  sim::SinusoidalInput u;
  const Eigen::MatrixXcd f = 2.0 * c.specified.x;  // desired state phasors F_n = 2 X_n
  for (Eigen::Index h = 0; h < f.cols(); ++h) {
    const double w = (h + 1) * c.specified.omega;
    const Eigen::MatrixXcd g = (std::complex<double>(0, w) * Eigen::MatrixXcd::Identity(6, 6) - a.cast<std::complex<double>>())
                                   .partialPivLu()
                                   .solve(c.spec.input_matrix.cast<std::complex<double>>());
    u.push_back({w, g.colPivHouseholderQr().solve(f.col(h))});
  }
  return u;
}

Eigen::MatrixXd Positions(const Eigen::MatrixXd& a, const sim::SinusoidalInput& u, const ThreeMassCase& c, int samples) {
  const Eigen::MatrixXcd ph = sim::SteadyStatePhasors(a, c.spec.input_matrix, u);
  Eigen::MatrixXd out(3, samples);
  for (int k = 0; k < samples; ++k) out.col(k) = sim::EvaluatePhasors(ph, u, c.spec.period * k / samples).tail(3);
  return out;
}

// Figure 27: the factorized plant against the desired one. Under the forcing designed for the
// desired A~ (eq. 55) the modal input gains differ (they depend on the left eigenvectors, i.e.
// on every mode), so the harmonics' amplitudes differ; with the forcing designed for the
// factorized plant (eq. 52) only the unassigned elements of mode 3 differ.
TEST(ThreeMass, ResponseFollowsTheDesiredWaveUnderItsDesignedForcing) {
  const ThreeMassCase c = ChapterFiveThreeMass();
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged);
  const auto u_desired = spec::ForcingInput(*c.specified.approx, c.specified.omega);
  const Eigen::MatrixXd want = Positions(c.specified.a, u_desired, c, 512);
  const Eigen::MatrixXd same = Positions(r.a, u_desired, c, 512);
  const Eigen::MatrixXd redesigned = Positions(r.a, RedesignedForcing(r.a, c), c, 512);
  for (int m = 0; m < 3; ++m) {
    const double rho_same = sim::Correlation(want.row(m).transpose(), same.row(m).transpose());
    const double rho = sim::Correlation(want.row(m).transpose(), redesigned.row(m).transpose());
    std::cout << "mass " << m + 1 << " correlation: desired forcing " << rho_same << ", redesigned " << rho << "\n";
    EXPECT_GT(rho, 0.95) << "mass " << m + 1;
  }
}

}  // namespace
}  // namespace modeshaper::assign
