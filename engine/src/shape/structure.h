#pragma once
// Structures of A~ for shapeability: read from an affine model (entries and equalities as
// given) or derived from any plant model from its exact Jacobian d vec(A~)/dp.
//
// For a physical model the achievable A~(p) form a manifold; near a design p its directions of
// motion are the range of J = d vec(A~)/dp. The linear structure at p is therefore: an entry is
// non-fixed when its row of J is nonzero; the equality constraints are the left null space of J
// (combinations of entries no parameter can move); per row of A~, rank(J rows of that row) free
// parameters before cross-row ties; rank(J) overall, so sum_i rank_i - rank(J) constraints tie
// several rows. Ranks are numerical (SVD of J scaled to unit rows and parameter-sized columns).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/models/plant_model.h"
#include "modeshaper/shape/shapeability.h"
#include "models/affine_model.h"

namespace modeshaper::shape::internal {

// Rows given as kinematic, or found: "auto" marks rows without parameters whose fixed part is
// one nonzero c z_j (j != i).
enum class KinematicMode { kAuto, kNone, kListed };
struct KinematicRows {
  KinematicMode mode = KinematicMode::kAuto;
  std::vector<int> rows;              // kListed: 0-based
  std::vector<std::string> paths;     // kListed: JSON pointer of each listed row
};

struct JacobianDiagnostics {
  int rank = 0;
  double sigma_max = 0;
  double sigma_last_kept = 0;         // smallest singular value counted in the rank (relative)
  double sigma_first_dropped = 0;     // largest one below the tolerance (relative), 0 if none
  std::vector<int> row_rank;          // per row of A~
  int parameters_used = 0;            // parameters left free (not held at a bound)
};

// `held[k]`: parameter k is held fixed (an active inequality bound). `rhs` of the returned
// constraints is 0 (the tangent structure has none).
Structure StructureFromJacobian(const models::PlantModel& model, const Eigen::VectorXd& p,
                                const std::vector<bool>& held, double rank_tolerance,
                                const KinematicRows& kinematic, JacobianDiagnostics* diag);

// Equalities keep their labels (JSON pointers); `held` free entries become fixed at their value.
Structure StructureFromAffine(const models::AffineModel& model, const Eigen::VectorXd& p,
                              const std::vector<bool>& held, const KinematicRows& kinematic);

struct StructureOptions {
  double rank_tolerance = 1e-8;
  KinematicRows kinematic;
};

// An affine model gives its structure as written; any other model's is derived at `p`.
Structure BuildStructure(const models::PlantModel& model, const Eigen::VectorXd& p, const std::vector<bool>& held,
                         const StructureOptions& options, JacobianDiagnostics* diag);

// A generic design near `base` (seeded): every parameter scaled by U(0.5, 1.5), zero ones set to
// U(0.5, 1.5), so that no rank drops by coincidence (e.g. all gains zero).
Eigen::VectorXd GenericPoint(const models::PlantModel& model, const Eigen::VectorXd& base, std::uint64_t seed);

// Throws JobError(kInconsistentConstraints) naming the first equality that contradicts the
// ones before it.
void CheckConsistency(const Structure& s, double tolerance);

// Throws JobError(kTooLarge) when deriving the structure would exceed the engine's limits.
void CheckJacobianSize(const models::PlantModel& model, const std::string& path);

}  // namespace modeshaper::shape::internal
