#pragma once
// The simulated plant's numerics (issue 6): a design -> a state that advances in fixed steps.
//   linear     dz/dt = A z + B u(t), exact: z = z_ss(t) + e^{A (t - t0)} (z0 - z_ss(t0)), the
//              periodic steady state in closed form and the transient by the matrix exponential
//              of one step (the same discretisation as modeshaper::sim::SimulateLti).
//   nonlinear  the n-link pendulum (eq. 93-99 before linearisation) with the same physical
//              parameters and gains, integrated by SUNDIALS CVODE (BDF, dense Newton):
//              M(theta) theta'' = -sum_j m_ij sin(theta_i - theta_j) theta_j'^2 - g_i sin theta_i
//                                 + K_s theta - C theta' + S (u(t) - K z),
//              M_ij(theta) = m_ij cos(theta_i - theta_j); m_ij, K_s, C, S as in the linear model.
#include <memory>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "modeshaper/sim/lti.h"

namespace modeshaper::plant {

enum class PlantKind { kLinear, kNonlinear };

// What a design document asks the plant to run. See docs/service.md for the accepted forms:
// {"system": {"a", "b"}}, {"model": {...}}, or a specify / simulate job result.
struct Design {
  PlantKind kind = PlantKind::kLinear;
  Eigen::MatrixXd a;             // closed-loop A~
  Eigen::MatrixXd b;             // input matrix
  sim::SinusoidalInput forcing;
  Eigen::VectorXd initial_state;
  nlohmann::json model;          // the plant model, when the design came from one
};

// Throws std::invalid_argument naming the offending field ("/model/type: ...").
Design ReadDesign(const nlohmann::json& doc);

class Plant {
 public:
  virtual ~Plant() = default;
  virtual const char* name() const = 0;
  // Advances the state by dt seconds.
  virtual void Step(double dt) = 0;
  virtual void Reset() = 0;
  virtual double time() const = 0;
  virtual const Eigen::VectorXd& state() const = 0;
  // The input applied at the current time (forcing minus state feedback for the nonlinear plant).
  virtual Eigen::VectorXd input() const = 0;
};

std::unique_ptr<Plant> MakePlant(const Design& design);

// The nonlinear pendulum's right-hand side, exposed for tests: dz/dt at (t, z).
Eigen::VectorXd PendulumRhs(const Design& design, double t, const Eigen::VectorXd& z);

}  // namespace modeshaper::plant
