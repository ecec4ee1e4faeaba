#pragma once
// Generic affine structure: A~ = A0 + sum_i p_i E_i, one parameter per free entry (named
// a_<row>_<col>, 1-based), with linear equalities among entries. Equalities that mention a
// fixed entry fold its value into the right-hand side; one that mentions only fixed entries
// must hold, or the structure is inconsistent.
#include "modeshaper/models/plant_model.h"

namespace modeshaper::models {

struct EntryTerm {
  int row = 0, col = 0;  // 0-based
  double coefficient = 0;
};
struct EntryEquality {
  std::vector<EntryTerm> terms;
  double rhs = 0;
};

class AffineModel : public PlantModel {
 public:
  // Throws JobError naming `path` pieces (/free/k, /equalities/k) for bad structure.
  AffineModel(Eigen::MatrixXd a0, std::vector<std::pair<int, int>> free,
              std::vector<EntryEquality> equalities, Eigen::MatrixXd input_matrix,
              const std::string& path);

  std::string type() const override { return "affine"; }
  int inputs() const override { return static_cast<int>(b_.cols()); }
  const std::vector<StateInfo>& state_info() const override { return states_; }
  const std::vector<Parameter>& parameters() const override { return params_; }
  Eigen::VectorXd DefaultParameters() const override;
  Eigen::MatrixXd ClosedLoop(const Eigen::VectorXd& p) const override;
  Eigen::MatrixXd InputMatrix(const Eigen::VectorXd&) const override { return b_; }
  Derivatives Differentiate(const Eigen::VectorXd& p) const override;
  std::vector<LinearEquality> equalities() const override { return equalities_; }

  const std::vector<std::pair<int, int>>& free_entries() const { return free_; }
  const Eigen::MatrixXd& base() const { return a0_; }

 private:
  Eigen::MatrixXd a0_;
  std::vector<std::pair<int, int>> free_;
  std::vector<LinearEquality> equalities_;
  Eigen::MatrixXd b_;
  std::vector<StateInfo> states_;
  std::vector<Parameter> params_;
};

}  // namespace modeshaper::models
