#pragma once
// Reference problems for factorize and realize, shared by tests, benchmarks and the
// chapter V experiment report.
#include <cstdint>

#include "modeshaper/assign/factorize.h"
#include "modeshaper/models/plant_model.h"
#include "modeshaper/spec/specify.h"

namespace modeshaper::assign {

// Thesis ch. V case study: three masses (app. E), forces on masses 1 and 3, a traveling wave of
// square pulses (duty 0.3: activation shorter than deactivation), mass 2 lagging mass 1 by
// 0.1 pi and mass 3 by 0.4 pi, period 3 pi, damping ratio 1e-4, mechanical completion.
struct ThreeMassCase {
  spec::SpecifyProblem spec;
  spec::SpecifyResult specified;
  models::ModelInstance model;   // mass_chain, 3 masses, actuated {1, 3}
  DualDomainProblem problem;     // magnitudes free, as in the thesis' count
};
ThreeMassCase ChapterFiveThreeMass();

// A chain of n/2 masses forced at the first and last, with random positive parameters and
// random gains: A~_true = A~(p_true). Its eigenstates are the targets; factorize starts from
// the nominal design (all parameters 1, damping 0.1, gains 0). Known by construction: A~_true
// satisfies the structure and every target.
struct KnownMassChain {
  models::ModelInstance model;
  Eigen::VectorXd true_parameters;
  Eigen::MatrixXd true_a;
  DualDomainProblem problem;
};
KnownMassChain RandomMassChain(int states, std::uint64_t seed);

}  // namespace modeshaper::assign
