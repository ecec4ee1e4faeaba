#pragma once
// A dense linear solver for Ipopt's KKT systems, installed as Ipopt's "ma27".
//
// Debian's Ipopt 3.11.9 is built with the HSL loader (coin/HSLLoader.h): the option
// linear_solver = "ma27" calls four Fortran-style entry points (ma27ad/bd/cd/id) through
// function pointers that a program may set itself with LSL_setMA27. This file implements those
// entry points, written here against MA27's documented calling sequence, with a dense
// Bunch-Kaufman LDL^T (LAPACK dsytrf/dsytrs) in place of MA27's multifrontal factorization:
//   ma27id  defaults (ICNTL, CNTL are accepted and ignored);
//   ma27ad  "analysis": checks the indices, asks for N*N reals (INFO(5)) and N+3 integers
//           (INFO(6)) of workspace, one elimination step;
//   ma27bd  factorization: assembles the triplets (one triangle, duplicates summed) into a dense
//           column-major lower triangle in A, factorizes it in place, keeps the pivots in IW,
//           reports the inertia (INFO(15) = number of negative eigenvalues, from D's 1x1 and 2x2
//           blocks) and a numerically zero pivot as IFLAG = 3 with the rank in INFO(2);
//           IFLAG = -3 / -4 with the needed size in INFO(2) when LIW / LA are too small;
//   ma27cd  solves with one right-hand side in place.
// The KKT systems of the optimize kind have a few dozen rows, where MUMPS' fixed cost per call
// was most of Ipopt's time; and unlike Debian's sequential MUMPS this is reentrant (no state
// outside the arrays Ipopt owns), so Ipopt trials can run on every thread.
#include <mutex>

namespace Ipopt {
class OptionsList;
}

namespace modeshaper::optimize::internal {

// Installs the dense entry points as Ipopt's MA27 (once per process, thread-safe) and sets the
// solve's options to use them: linear_solver = ma27, workspace factors 1 (the sizes asked for
// are exact), no MC19 scaling, and a fixed pivot tolerance (Bunch-Kaufman has none to raise).
void UseDenseMa27(Ipopt::OptionsList& options);

// Only the installation (what UseDenseMa27 does first); Ipopt's exported ma27ad_ ... ma27id_
// then forward to the dense entry points. For tests of the entry points themselves.
void InstallDenseMa27();

// Every Ipopt solve that uses MUMPS (KKT order above kDenseMa27MaxOrder) holds this lock from
// creating its IpoptApplication to releasing it: Debian's sequential MUMPS is not reentrant
// (two concurrent solves crashed, and a concurrent release aborted it). One lock for the whole
// engine, so optimize and realize jobs running side by side in the server are serialised too.
std::mutex& MumpsMutex();

// Largest KKT order (variables + constraints) sent to the dense solver: its memory is
// order^2 doubles per solve and its time order^3; larger problems stay with MUMPS.
constexpr int kDenseMa27MaxOrder = 400;

}  // namespace modeshaper::optimize::internal
