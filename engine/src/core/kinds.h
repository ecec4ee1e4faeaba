#pragma once
// The table of built-in job kinds. Each kind lives in its own module and exposes one factory.
#include <vector>

#include "modeshaper/job.h"

namespace modeshaper::internal {

JobKind SpecifyKind();
JobKind SimulateKind();
JobKind OptimizeKind();
JobKind FactorizeKind();
JobKind RealizeKind();
JobKind InverseDynamicsKind();
JobKind ShapeabilityKind();
JobKind ParetoKind();

std::vector<JobKind> BuiltinKinds();

}  // namespace modeshaper::internal
