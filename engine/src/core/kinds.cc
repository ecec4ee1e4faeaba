#include "core/kinds.h"

namespace modeshaper::internal {

std::vector<JobKind> BuiltinKinds() {
  return {SpecifyKind(), SimulateKind(), FactorizeKind(), RealizeKind(), OptimizeKind(), InverseDynamicsKind(), ShapeabilityKind(), ParetoKind()};
}

}  // namespace modeshaper::internal
