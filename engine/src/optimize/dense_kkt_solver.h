#pragma once
// Ipopt's linear solver for this kind's problems: a dense Bunch-Kaufman LDL^T (LAPACK dsytrf)
// of the whole KKT matrix, with the inertia Ipopt asks for, in place of MUMPS. The KKT systems
// here have a few dozen rows, where MUMPS' fixed cost per call dominated Ipopt's time, and
// MUMPS (Debian's sequential build) is not reentrant; this solver is, so Ipopt trials run in
// parallel. Built on Ipopt 3.11.9's internal headers (vendored in ipopt_3_11_9/, matching
// Debian's coinor-libipopt-dev 3.11.9 exactly).
#include <coin/IpIpoptApplication.hpp>

// Ipopt's own headers, compiled with the project's warnings relaxed as for system headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#include "optimize/ipopt_3_11_9/IpAlgBuilder.hpp"
#include "optimize/ipopt_3_11_9/IpSparseSymLinearSolverInterface.hpp"
#include "optimize/ipopt_3_11_9/IpStdAugSystemSolver.hpp"
#include "optimize/ipopt_3_11_9/IpTSymLinearSolver.hpp"
#pragma GCC diagnostic pop

namespace modeshaper::optimize::internal {

// An algorithm builder whose augmented-system solver is the dense LDL^T; pass it to
// IpoptApplication::OptimizeNLP with the option linear_solver = "custom". One per solve.
Ipopt::SmartPtr<Ipopt::AlgorithmBuilder> MakeDenseKktAlgorithmBuilder();

}  // namespace modeshaper::optimize::internal
