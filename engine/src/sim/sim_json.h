#pragma once
// JSON forms shared by the kinds that produce or consume forcing and responses.
#include <optional>

#include "modeshaper/io/reader.h"
#include "modeshaper/sim/lti.h"

namespace modeshaper::sim {

// [{"omega": w, "amplitude": [m], "phase": [m]}] meaning u_i = sum a_i sin(w t + phi_i).
SinusoidalInput ReadSinusoids(const Reader& r, Eigen::Index inputs);
Json SinusoidsJson(const SinusoidalInput& u);

// A periodic reference: {"period": P, "states": {rows N, cols K}} sampled evenly over [0, P).
struct Reference {
  double period = 0;
  Eigen::MatrixXd states;
};
Reference ReadReference(const Reader& r, Eigen::Index states);
Eigen::VectorXd ReferenceAt(const Reference& ref, double t);  // periodic linear interpolation

struct ResponseOptions {
  double settling_tolerance = 0.02;
  double shape_threshold = 0.99;
  Eigen::Index max_output_samples = 2000;
  double period = 0;  // > 0: per-period fidelity and shape settling against the steady state
};
ResponseOptions ReadResponseOptions(const Reader& spec);

// The samples ResponseJson needs: every stride-th (at most max_output_samples) and the last
// period, with shape settling computed during the run. Pass it to SimulateLti.
Sampling SamplingFor(const ResponseOptions& o, const Reference* reference, double duration, double rate);

// Settling, final-period fidelity against the steady state (and a reference, if any), and the
// response decimated to at most max_output_samples. `r` from SimulateLti with SamplingFor(o, ...)
// or with every sample kept.
Json ResponseJson(const LtiResponse& r, const ResponseOptions& o, const Reference* reference);

}  // namespace modeshaper::sim
