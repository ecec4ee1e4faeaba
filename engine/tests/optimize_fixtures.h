#pragma once
// Thesis problems for the optimize tests: the three-link pendulum of ch. VI (eq. 93-101).
#include <cmath>
#include <numbers>
#include <string>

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

}  // namespace modeshaper::optimize::testing
