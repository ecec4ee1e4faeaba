// Constructors, nominal designs and the JSON factory of the plant models.
#include <algorithm>
#include <random>
#include <set>

#include "models/affine_model.h"
#include "models/cavity_chain.h"
#include "models/mass_chain.h"
#include "models/pendulum_chain.h"
#include "models/single_pendulum.h"

namespace modeshaper::models {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Parameter Phys(std::string name, std::string unit, std::string description, double lower = 0.0) {
  Parameter p;
  p.name = std::move(name);
  p.unit = std::move(unit);
  p.description = std::move(description);
  p.lower = lower;
  p.upper = kInf;
  return p;
}

std::vector<std::string> InputNames(const std::string& prefix, const std::vector<int>& set) {
  std::vector<std::string> out;
  for (int i : set) out.push_back(prefix + std::to_string(i));
  return out;
}

}  // namespace

std::vector<InputInfo> PlantModel::input_info() const {
  std::vector<InputInfo> out;
  for (int c = 1; c <= inputs(); ++c) out.push_back({"u" + std::to_string(c), ""});
  return out;
}

int PlantModel::physical_count() const {
  const auto& ps = parameters();
  return static_cast<int>(std::count_if(ps.begin(), ps.end(),
                                         [](const Parameter& p) { return p.kind == ParameterKind::kPhysical; }));
}

int PlantModel::IndexOf(const std::string& name) const {
  const auto& ps = parameters();
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps[i].name == name) return static_cast<int>(i);
  return -1;
}

Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> PlantModel::FreeEntries() const {
  const int n = states();
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> free = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(n, n, false);
  std::mt19937_64 rng(0x5eed);
  std::uniform_real_distribution<double> unit(0.5, 1.5);
  const Eigen::VectorXd base = DefaultParameters();
  for (int trial = 0; trial < 2; ++trial) {
    Eigen::VectorXd p = base;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double scale = base(i) != 0.0 ? base(i) : 1.0;
      p(i) = scale * unit(rng);
    }
    const Derivatives d = Differentiate(p);
    for (int k = 0; k < d.jacobian.outerSize(); ++k)
      for (Eigen::SparseMatrix<double>::InnerIterator it(d.jacobian, k); it; ++it)
        if (it.value() != 0.0) free(static_cast<int>(it.row()) / n, static_cast<int>(it.row()) % n) = true;
  }
  return free;
}

CavityChain::CavityChain(int cavities, std::vector<int> pumped) : n_(cavities), pumped_(std::move(pumped)) {
  for (int i = 1; i <= n_; ++i) states_.push_back({"V" + std::to_string(i), "m^3", false});
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("kappa" + std::to_string(i), "Pa/m^3", "pressure per volume of cavity " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("R" + std::to_string(i), "m", "radius of tube " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("L" + std::to_string(i), "m", "length of tube " + std::to_string(i)));
  params_.push_back(Phys("eta", "Pa*s", "dynamic viscosity of the fluid"));
  AddGains(&params_, InputNames("pump", pumped_), "m^3/s");
}

Eigen::VectorXd CavityChain::DefaultParameters() const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(parameter_count());
  p.segment(0, n_).setConstant(1.0e8);     // Pa/m^3
  p.segment(n_, n_).setConstant(2.0e-3);   // 2 mm tubes
  p.segment(2 * n_, n_).setConstant(0.1);  // 10 cm long
  p(3 * n_) = 1.0e-3;                      // water
  return p;
}

MassChain::MassChain(int masses, std::vector<int> actuated) : n_(masses), actuated_(std::move(actuated)) {
  for (int i = 1; i <= n_; ++i) states_.push_back({"x" + std::to_string(i) + "_dot", "m/s", false});
  for (int i = 1; i <= n_; ++i) states_.push_back({"x" + std::to_string(i), "m", true});
  for (int i = 1; i <= n_; ++i) params_.push_back(Phys("m" + std::to_string(i), "kg", "mass " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("k" + std::to_string(i), "N/m",
                           i == 1 ? "spring from the wall to mass 1" : "spring between masses " + std::to_string(i - 1) + " and " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("c" + std::to_string(i), "N*s/m",
                           i == 1 ? "damper from the wall to mass 1" : "damper between masses " + std::to_string(i - 1) + " and " + std::to_string(i)));
  AddGains(&params_, InputNames("force", actuated_), "N");
}

Eigen::VectorXd MassChain::DefaultParameters() const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(parameter_count());
  p.segment(0, n_).setConstant(1.0);
  p.segment(n_, n_).setConstant(1.0);
  p.segment(2 * n_, n_).setConstant(0.1);
  return p;
}

PendulumChain::PendulumChain(int links, std::vector<int> actuated, PendulumActuation mode, bool dampers,
                             double gravity)
    : n_(links), actuated_(std::move(actuated)), mode_(mode), dampers_(dampers), g_(gravity) {
  for (int i = 1; i <= n_; ++i) states_.push_back({"theta" + std::to_string(i) + "_dot", "rad/s", false});
  for (int i = 1; i <= n_; ++i) states_.push_back({"theta" + std::to_string(i), "rad", true});
  for (int i = 1; i <= n_; ++i) params_.push_back(Phys("M" + std::to_string(i), "kg", "mass of link " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i) params_.push_back(Phys("l" + std::to_string(i), "m", "length of link " + std::to_string(i)));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("I" + std::to_string(i), "kg*m^2", "inertia of link " + std::to_string(i) + " about its centre of mass"));
  for (int i = 1; i <= n_; ++i)
    params_.push_back(Phys("k" + std::to_string(i), "N*m/rad", "rotational spring at joint " + std::to_string(i)));
  if (dampers_)
    for (int i = 1; i <= n_; ++i)
      params_.push_back(Phys("c" + std::to_string(i), "N*m*s/rad", "rotational damper at joint " + std::to_string(i)));
  AddGains(&params_, InputNames(mode_ == PendulumActuation::kLink ? "torque_link" : "torque_joint", actuated_), "N*m");
}

Eigen::VectorXd PendulumChain::DefaultParameters() const {
  // Inside the thesis' tight bounds (Table II).
  Eigen::VectorXd p = Eigen::VectorXd::Zero(parameter_count());
  p.segment(0, n_).setConstant(0.03);
  p.segment(n_, n_).setConstant(0.03);
  p.segment(2 * n_, n_).setConstant(0.0105);
  p.segment(3 * n_, n_).setConstant(0.03);
  if (dampers_) p.segment(4 * n_, n_).setConstant(0.001);
  return p;
}

SinglePendulum::SinglePendulum(bool actuated, double gravity) : actuated_(actuated), g_(gravity) {
  states_ = {{"theta_dot", "rad/s", false}, {"theta", "rad", true}};
  params_ = {Phys("m", "kg", "mass"), Phys("l", "m", "pivot to centre of mass"),
             Phys("I", "kg*m^2", "inertia about the pivot"), Phys("k", "N*m/rad", "joint spring"),
             Phys("c", "N*m*s/rad", "joint damper")};
  if (actuated_) AddGains(&params_, {"torque"}, "N*m");
}

Eigen::VectorXd SinglePendulum::DefaultParameters() const {
  Eigen::VectorXd p = Eigen::VectorXd::Zero(parameter_count());
  p.head(5) << 0.1, 0.2, 0.004, 0.05, 0.001;
  return p;
}

}  // namespace modeshaper::models
