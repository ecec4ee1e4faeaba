#pragma once
// Degree of shapeability (thesis app. F, Lemma 1, eq. 112-113, Corollary 1).
//
// A structure of A~ is the set of its non-fixed entries plus linear equality constraints among
// them. Lemma 1: the number of eigenstates that can be fully specified is the smallest number of
// free parameters left in any counted row. eq. 113 associates every constraint that ties
// several rows with one of them so that this minimum is as large as possible.
//
// The count here is basis-independent: it depends only on the span of the constraints, never on
// how they are written. An "association" is a set B of pivot entries, one per independent
// constraint, such that the constraint matrix restricted to B is nonsingular (every constraint
// is solved for its own entry). Row i keeps f_i - |B ∩ row i| free parameters, and
//   delta = max_B min_i (f_i - |B ∩ row i|)
// is a matroid intersection (the column matroid of the constraints with a partition matroid of
// row capacities f_i - s), solved exactly by augmenting paths (the matroid generalisation of the
// max-flow bottleneck assignment). Equivalently delta is the largest s with
//   c(R) <= sum_{i in R} (f_i - s)   for every set R of counted rows,
// c(R) = dim(span(constraints) ∩ coordinates of rows R): no group of rows is tied by more
// independent constraints than its rows can absorb.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::shape {

// How a row of A~ enters the count.
enum class RowTreatment {
  kNotSet = 0,
  kCounted,            // a row with parameters (or a fixed row that is not kinematic): counted
  kKinematicEmbedded,  // dz_i/dt = c z_j with no parameters: satisfied by the eigenvector
                       // (x_i = c x_j / lambda), not counted (thesis app. G, eq. 101)
};

struct RowInfo {
  std::string name;
  RowTreatment treatment = RowTreatment::kNotSet;
  int derived_from = -1;  // kinematic rows: the state j in dz_i/dt = c z_j (0-based)
};

// One linear equality among non-fixed entries: sum_k coefficient_k * entry[index_k] = rhs.
struct StructureConstraint {
  std::vector<std::pair<int, double>> terms;  // index into Structure::entries
  double rhs = 0;
  std::string label;                          // JSON pointer of the constraint as given, or ""
};

struct Structure {
  int states = 0;
  std::vector<RowInfo> rows;                  // size states
  std::vector<std::pair<int, int>> entries;   // non-fixed entries (row, col), 0-based
  std::vector<StructureConstraint> constraints;
  // Provenance: "given" (an affine structure) or "jacobian" (derived from a physical model).
  std::string source;
};

struct ShapeabilityOptions {
  // Relative pivot tolerance of the eliminations (entries below it count as zero).
  double pivot_tolerance = 1e-9;
};

struct RowCount {
  int entries = 0;              // f_i: non-fixed entries of the row
  int within_row_rank = 0;      // independent constraints that involve this row only (N_i)
  int free_parameters = 0;      // eq. 112 per row before cross-row ties: f_i - N_i
  int associated = 0;           // constraints associated with the row in the winning association
  int free_after_association = 0;  // f_i - associated
};

struct ConstraintAssociation {
  int constraint = -1;          // index into Structure::constraints
  std::vector<int> rows;        // rows the constraint involves (0-based, sorted)
  bool redundant = false;       // implied by the constraints before it: associated with no row
  int row = -1;                 // associated row
  int pivot_entry = -1;         // entry (index into Structure::entries) it is solved for
};

struct ShapeabilityReport {
  int delta = 0;                       // eq. 113, basis-independent
  int rank = 0;                        // independent constraints
  int cross_row = 0;                   // rank - sum_i within_row_rank
  std::vector<RowCount> rows;          // per row (kinematic rows: zeros)
  std::vector<ConstraintAssociation> association;  // one per given constraint
  std::vector<int> bottleneck_rows;    // counted rows whose free_after_association == delta
  // eq. 113 applied literally to the constraints as written (bottleneck assignment by max flow
  // over each constraint's rows, no recombination). >= delta; equal when the written basis
  // already exposes every tie (e.g. constraints with disjoint supports).
  int delta_as_written = 0;
  std::vector<int> association_as_written;  // associated row per constraint (-1: redundant)
  int augmentations = 0;               // augmenting paths used (solver statistics)
};

// Computes delta and the winning association. Throws JobError(kInternal) if the eliminations
// lose consistency numerically (never for well-scaled input).
ShapeabilityReport Shapeability(const Structure& s, const ShapeabilityOptions& options = {});

// Q specified eigenstates (conjugates counted separately) are shapeable when Q <= delta.
inline bool Shapeable(int eigenstates, int delta) { return eigenstates <= delta; }

}  // namespace modeshaper::shape
