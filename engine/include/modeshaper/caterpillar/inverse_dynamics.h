#pragma once
// Inverse dynamics of the extensible-link chain (eq. 1-2, 11-15).
//
// Per frame the unknowns are u = [R_0, F_1, T_1, R_1, ..., F_{n-1}, T_{n-1}, R_{n-1}, F_n, T_n]
// (eq. 11, 5n entries). F_k is the force link k exerts on link k+1 at joint k, T_k the torque;
// R_k the reaction on each adjacent link from the proleg at joint k (the proleg's total is
// 2 R_k for k >= 1, R_0 for the terminal proleg). The 3n Newton-Euler equations A(theta, L) u = b
// (eq. 12; b holds gravity and, in the dynamic mode, the inertial terms) are solved as eq. 14:
// min ||A u - b|| with R = 0 for prolegs in swing and joints without a proleg, T_n = 0, F_n from
// eq. 13, vertical stance reactions >= 0 and links without ground contact in axial compression.
// The equilibrium equations leave 2s - 3 reaction components free when s prolegs grip (II.3.b
// counts equalities and unknowns; the system is under-determined, not over-determined, whenever
// three or more prolegs grip), so among the equilibrium solutions the one nearest a prior
// (zero by default: the minimum-norm reactions) is taken, weighted far below equilibrium.
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/caterpillar/model.h"
#include "modeshaper/status.h"

namespace modeshaper::caterpillar {

enum class DynamicsMode { kQuasiStatic, kDynamic };
// Which links are held in axial compression (II.3.b, Figure 10).
enum class CompressionRule {
  kUnsupportedLinks,  // every link with no attached proleg in stance (the thesis' rule)
  kSwingLinks,        // only links whose own proleg is in swing
  kNone,
};

struct IdOptions {
  DynamicsMode mode = DynamicsMode::kQuasiStatic;
  CompressionRule compression = CompressionRule::kUnsupportedLinks;
  double compression_min = 0;        // N: axial compression >= this on constrained joints
  double equilibrium_weight = 1e3;   // weight of ||A u - b|| (scaled by body weight) over the prior
  double internal_weight = 1e-6;     // prior weight of internal forces relative to reactions
};

// Index of each unknown in u.
struct UnknownLayout {
  int links = 0;
  int Force(int joint) const { return 2 + 5 * (joint - 1); }     // joint 1..n, x then y
  int Torque(int joint) const { return Force(joint) + 2; }       // joint 1..n
  int Reaction(int joint) const { return joint == 0 ? 0 : Force(joint) + 3; }  // joint 0..n-1
  int Size() const { return 5 * links; }
};

// Everything the solve needs about one frame.
struct IdFrameInput {
  Pose pose;
  Eigen::Matrix2Xd acceleration;     // 2 x n centre-of-mass accelerations (zero: quasi-static)
  Eigen::VectorXd angular_acceleration;  // n
  std::vector<bool> stance;          // per proleg
  Eigen::Vector2d boundary_force = Eigen::Vector2d::Zero();  // F_n, eq. 13
  bool boundary_given = true;        // false: F_n is an unknown too (the synthetic generator)
  Eigen::VectorXd prior;             // 5n, or empty for zero
};

struct IdFrame {
  SolveStatus status = SolveStatus::kNotSet;
  Eigen::VectorXd u;
  double residual = 0;   // ||A u - b|| with force rows / body weight, torque rows / (BW * mean L)
  int active = 0;        // inequality constraints holding with equality
};

// eq. (12): rows 3(k-1) .. 3(k-1)+2 are link k's x force, y force and moment about its centre.
Eigen::MatrixXd EquilibriumMatrix(const CaterpillarModel& m, const Pose& pose);
Eigen::VectorXd EquilibriumRhs(const CaterpillarModel& m, const Eigen::Matrix2Xd& acceleration,
                               const Eigen::VectorXd& angular_acceleration);
// eq. (13) with the inertial terms of the dynamic mode: F_n = sum G - sum M (g + a).
Eigen::Vector2d BoundaryForce(const CaterpillarModel& m, const Eigen::Vector2d& total_reaction,
                              const Eigen::Matrix2Xd& acceleration);

IdFrame SolveIdFrame(const CaterpillarModel& m, const IdFrameInput& in, const IdOptions& o);

// Total ground reaction of proleg p in u (2 R_k, or R_0 at joint 0).
Eigen::Vector2d ProlegReaction(const CaterpillarModel& m, const Eigen::VectorXd& u, int proleg);
// Internal force at joint k (1..n) resolved on link k: axial (> 0 compression) and shear.
Eigen::Vector2d AxialShear(const Pose& pose, const Eigen::VectorXd& u, const UnknownLayout& layout, int joint);

// eq. (16): uncentred correlation of two sampled traces (uniform sampling); NaN when either is 0.
double TraceCorrelation(const Eigen::VectorXd& s, const Eigen::VectorXd& m);

}  // namespace modeshaper::caterpillar
