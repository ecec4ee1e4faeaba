#pragma once
// Thesis problems for the optimize tests: the three-link pendulum of ch. VI (eq. 93-101).
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "modeshaper/optimize/nlp.h"
#include "modeshaper/optimize/spec.h"

namespace modeshaper::optimize::testing {

// lambda = -0.1 + (pi/2) j, x_s = [1, e^{j pi/4}, e^{j pi/2}], phi = -0.4 (ch. VI).
inline Json PendulumSpec(const std::string& actuated = "[1,2]", const std::string& preset = "tight",
                         const std::string& formulation = "strict", const std::string& backend = "\"ipopt\"") {
  const double c = std::cos(std::numbers::pi / 4);
  return Json::parse(R"({"model": {"type": "pendulum_chain", "links": 3, "actuated": )" + actuated +
                     R"(}, "targets": [{"eigenvalue": [-0.1, )" + std::to_string(std::numbers::pi / 2) +
                     R"(], "positions": [[1, 0], [)" + std::to_string(c) + "," + std::to_string(c) +
                     R"(], [0, 1]]}], "phi": -0.4, "formulation": ")" + formulation + R"(", "backend": )" + backend +
                     R"(, "bounds": {"preset": ")" + preset + R"("}, "starts": {"random": 4}})");
}

inline OptimizeSpec Read(const Json& spec) { return ReadOptimizeSpec(Reader(spec, "/spec")); }

// Test problems' bounds held as members: box [lower, upper], constraint bounds (none by
// default), the derivative-free scale (the box width); smooth. Subclasses give Evaluate.
class BoundedNlp : public Nlp {
 public:
  BoundedNlp(Eigen::VectorXd lower, Eigen::VectorXd upper, Eigen::VectorXd c_lower = {}, Eigen::VectorXd c_upper = {})
      : lower_(std::move(lower)), upper_(std::move(upper)), c_lower_(std::move(c_lower)), c_upper_(std::move(c_upper)),
        scale_(upper_ - lower_) {}
  int variables() const override { return static_cast<int>(lower_.size()); }
  int constraints() const override { return static_cast<int>(c_upper_.size()); }
  const Eigen::VectorXd& lower() const override { return lower_; }
  const Eigen::VectorXd& upper() const override { return upper_; }
  const Eigen::VectorXd& constraint_lower() const override { return c_lower_; }
  const Eigen::VectorXd& constraint_upper() const override { return c_upper_; }
  const Eigen::VectorXd& scale() const override { return scale_; }
  bool smooth() const override { return true; }

 private:
  Eigen::VectorXd lower_, upper_, c_lower_, c_upper_, scale_;
};

}  // namespace modeshaper::optimize::testing
