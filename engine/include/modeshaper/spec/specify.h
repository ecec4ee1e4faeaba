#pragma once
// The `specify` job: trajectories -> X, Lambda, A~ and the forcing that excites them.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/spec/fourier.h"
#include "modeshaper/sim/lti.h"

namespace modeshaper::spec {

// Kinematic completion (eq. 25-27). With kNone every state has its own trajectory. With
// kMechanical the trajectories are positions and velocities are derived as x_v = lambda x_s;
// the state vector is [velocities; positions] (the thesis' models) or [positions; velocities].
// With kGeneral the derived states follow x_kd = (lambda I - A22)^-1 A21 x_s and are appended
// after the specified ones (the thesis' eq. 25 writes (A22 - lambda I)^-1, a sign slip: the
// kd rows of A~ x = lambda x give A21 x_s + A22 x_kd = lambda x_kd).
enum class Completion { kNone, kMechanical, kGeneral };

struct SpecifyProblem {
  double period = 0;
  int harmonics = 0;     // 0 = N/2
  double zeta = 0.001;
  std::vector<Trajectory> trajectories;
  Completion completion = Completion::kNone;
  bool velocity_first = true;
  Eigen::MatrixXd a21, a22;  // kGeneral only
  Eigen::MatrixXd input_matrix;  // N x m; empty = identity
  double real_tolerance = 1e-9;  // on max |Im A~| / max(1, max |A~|)
  double condition_limit = 1e12; // on cond(X~)
};

struct ForcingSolution {
  Eigen::MatrixXcd phasors;   // m x H: u(t) = sum_n Re(U_n e^{j n w t})
  Eigen::VectorXd residual;   // per harmonic ||X~ G(jnw) U_n - F_n|| / ||F_n||
  Eigen::VectorXd fidelity;   // per state eq. 16 correlation of the predicted steady state
                              // with the Fourier representation
};

struct SpecifyResult {
  int states = 0;              // N
  int harmonics = 0;           // H
  double omega = 0;            // fundamental, 2 pi / P
  Eigen::MatrixXcd fourier;    // n_traj x H, F = 2 c
  Eigen::VectorXd dc;          // removed DC per trajectory
  Eigen::MatrixXcd x;          // N x H (eq. 46, completed)
  Eigen::VectorXcd lambda;     // H (eq. 54)
  bool complete = false;       // 2H == N: A~ defined
  Eigen::MatrixXd a;           // N x N (eq. 42)
  double imag_residual = 0;    // max |Im A~| / max(1, max |A~|)
  double condition = 0;        // cond(X~) in the 2-norm
  double eigen_error = 0;      // max relative error of eig(A~) against lambda
  Eigen::VectorXcd eigenvalues;// eig(A~), matched to [lambda, conj(lambda)]
  Eigen::MatrixXd input_matrix;
  std::optional<ForcingSolution> exact;   // eq. 52
  std::optional<ForcingSolution> approx;  // eq. 55
  Eigen::MatrixXcd modal_gain;            // 2H x m: G(jnw) rows for the resonant modes
  Eigen::VectorXd fourier_fidelity;       // per trajectory: eq. 16 of Fourier vs desired (zero mean)
  Eigen::VectorXd fourier_rms;            // per trajectory: RMS(Fourier - desired) / RMS(desired)
  // Solver statistics.
  bool modal_forcing = false;             // eq. 52 solved in modal coordinates (B full row rank)
  int input_rank = 0;                     // rank of B' = X~^-1 B
};

// The checks that need no numerics, shared by `validate` and Specify: no trajectories, odd N
// with the default H, H > N/2, H above what a trajectory's samples resolve. Throws JobError
// naming the /spec/... field.
void CheckSpecification(const SpecifyProblem& p);

// Throws JobError (naming /spec/... fields) for what CheckSpecification rejects, singular or
// ill-conditioned X, a non-real A~.
SpecifyResult Specify(const SpecifyProblem& p);

// The forcing as a sum of sinusoids at the harmonics.
sim::SinusoidalInput ForcingInput(const ForcingSolution& f, double omega);

}  // namespace modeshaper::spec
