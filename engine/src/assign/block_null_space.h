#pragma once
// Null space of the Jacobian of eq. 83 by its block-arrow structure. The columns of mode k
// (its remaining x_k elements and a free gamma_k) touch only mode k's rows (eq. 71 real and
// imaginary parts and eq. 79), the free entries of A~ touch every mode and eq. 72. Eliminating
// the N/2 dense mode blocks D_k ((2N+1) x <=2N, one column-pivoted QR each) leaves a small
// dense system for the free entries: the equalities plus the compatibility conditions
// U_k^T B_k da = 0 (U_k: left null space of D_k). Then
//   null(J) = { da = N_a s,  dx_k = -D_k^+ B_k N_a s + V_k t_k }   (V_k = null(D_k)),
// of dimension (columns - rank J); row-rank deficiency of J is found on the way, not later.
// Cost O(N/2 * (2N)^3 + F^2 * rows) instead of a sparse QR of J^T with Q applied to d vectors.
#include "assign/dual_domain_system.h"

namespace modeshaper::assign {

struct BlockNullSpace {
  Eigen::MatrixXd z;          // columns() x d, orthonormal columns, rows in y~ column order
  Eigen::Index rank = 0;      // numerical rank of J
  Eigen::Index rows = 0;      // rows of J (equations)
};

// `tolerance` is relative (per block: to its largest pivot; the equalities and compatibility
// rows are normalised to unit length first).
//
// pin_phases: evaluate the basis with the null structure J has at a root. There each mode's
// phase direction j*x_k (x_k -> e^{j theta} x_k keeps eq. 71 and 79) is in null(D_k); at a
// start off the root it is not, and a fill chosen there may leave a phase unpinned, so the
// Jacobian turns singular as Newton approaches the root. With pin_phases each D_k whose
// phase direction is not already cut by an assigned element is projected onto the complement
// of that direction (exact at a root), so the fill pins every phase.
BlockNullSpace ComputeBlockNullSpace(const DualDomainSystem& sys, const SparseMatrix& j, const Eigen::VectorXd& y,
                                     double tolerance, bool pin_phases);

}  // namespace modeshaper::assign
