#pragma once
// Plant models: named, unit-carrying parameters -> closed-loop A~(p) = A(p) - B(p) K, the
// input matrix B(p), and exact derivatives dA~/dp (forward-mode automatic differentiation for
// physical parameters, closed form for gains). Parameter vector layout: physical parameters
// first, then the gains K (inputs x states, row-major: K1 = K(1,1), K2 = K(1,2), ... as in the
// thesis' appendices D-E).
#include <limits>
#include <memory>
#include <utility>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include "modeshaper/io/reader.h"

namespace modeshaper::models {

enum class ParameterKind { kPhysical, kGain };

struct Parameter {
  std::string name;    // "m1", "k2", "K7", "R3", ...
  std::string unit;    // SI
  ParameterKind kind = ParameterKind::kPhysical;
  std::string description;
  double lower = -std::numeric_limits<double>::infinity();  // physical limits (e.g. mass > 0)
  double upper = std::numeric_limits<double>::infinity();
};

// sum_k coefficient_k * p[index_k] = rhs
struct LinearEquality {
  std::vector<std::pair<int, double>> terms;
  double rhs = 0;
  std::string label;
};

struct StateInfo {
  std::string name;    // "x1_dot", "theta2", "V3"
  std::string unit;
  bool kinematic = false;  // its row of A~ is a fixed kinematic identity (d pos/dt = vel)
};

struct InputInfo {
  std::string name;    // "force2", "torque_link1", "pump3": the input column of B
  std::string unit;    // SI unit of the input u
};

struct Derivatives {
  Eigen::MatrixXd a;                       // A~(p), N x N
  Eigen::SparseMatrix<double> jacobian;    // d vec(A~) / dp, (N*N) x P, vec row-major: i*N + j
};

class PlantModel {
 public:
  virtual ~PlantModel() = default;

  virtual std::string type() const = 0;
  int states() const { return static_cast<int>(state_info().size()); }
  virtual int inputs() const = 0;
  // One per column of B; the default names them u1..um without a unit.
  virtual std::vector<InputInfo> input_info() const;
  virtual const std::vector<StateInfo>& state_info() const = 0;
  virtual const std::vector<Parameter>& parameters() const = 0;
  int parameter_count() const { return static_cast<int>(parameters().size()); }
  int physical_count() const;
  int IndexOf(const std::string& name) const;  // -1 when absent

  // A nominal design (physically plausible, all gains zero).
  virtual Eigen::VectorXd DefaultParameters() const = 0;

  virtual Eigen::MatrixXd ClosedLoop(const Eigen::VectorXd& p) const = 0;
  virtual Eigen::MatrixXd InputMatrix(const Eigen::VectorXd& p) const = 0;
  virtual Derivatives Differentiate(const Eigen::VectorXd& p) const = 0;

  // Linear equalities the parameters must satisfy (the affine model's ties; none for the
  // physical models, whose couplings are in A~(p) itself).
  virtual std::vector<LinearEquality> equalities() const { return {}; }

  // Which entries of A~ can move at all: an entry is free when some parameter moves it at a
  // generic point (seeded random parameters inside the limits). Kinematic and structurally
  // zero entries are fixed.
  Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic> FreeEntries() const;
};

// Builds a model from {"type": ..., <type options>, "parameters": {name: value}} and returns
// the parameter vector (defaults overridden by the named values; unknown names are errors).
struct ModelInstance {
  std::unique_ptr<PlantModel> model;
  Eigen::VectorXd parameters;
};
ModelInstance ReadModel(const Reader& r);
Json ModelJson(const PlantModel& m, const Eigen::VectorXd& p);  // parameters by name, A~, B
// The structure of A~ at p for results (docs/models.md): state layout, input columns, each
// entry's class (free, fixed with its value, tied by a reduced linear equality to other
// entries), from FreeEntries() and assign::StructureFromModel. Tie analysis is skipped (and
// said so) when the dense Jacobian would exceed kStructureDenseLimit doubles, or when the
// model's equalities contradict each other.
inline constexpr double kStructureDenseLimit = 3e5;
Json ModelStructureJson(const PlantModel& m, const Eigen::VectorXd& p);
std::vector<std::string> ModelTypes();

}  // namespace modeshaper::models
