#pragma once
// Inverse kinematics (eq. 8-10): per frame, the configuration z that best explains the marker
// positions in the least-squares sense, with every joint kept above the ground. Solved by a
// bounded Levenberg-Marquardt method: each step is a least-squares problem with the linearised
// ground and positive-length constraints (LSI, see lsi.h), warm-started from the previous frame.
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/caterpillar/model.h"
#include "modeshaper/status.h"

namespace modeshaper::caterpillar {

struct IkOptions {
  int max_iterations = 100;
  double step_tolerance = 1e-12;   // stop when ||dz|| (angles scaled by the mean link length)
                                   // is below this times (1 + ||z||)
  bool ground_constraint = true;   // eq. 8: y(p_k) >= ground_height for every joint
  double min_length_fraction = 0.2;// L_k >= this * reference length
};

struct IkFrame {
  SolveStatus status = SolveStatus::kNotSet;
  Eigen::VectorXd z;
  double rms_residual = 0;   // sqrt(J_1 / markers), m
  double max_residual = 0;   // largest single marker distance, m
  int iterations = 0;
  int active_ground = 0;     // joints within 1e-9 m of the ground at the solution
};

// One frame; `start` is the warm start.
IkFrame SolveFrame(const CaterpillarModel& m, const Eigen::VectorXd& markers, const Eigen::VectorXd& start,
                   const IkOptions& o);
// A straight chain at reference lengths placed on the markers: the cold start for frame 0.
Eigen::VectorXd InitialGuess(const CaterpillarModel& m, const Eigen::VectorXd& markers);
// Every frame in order, each warm-started from the previous solution. `tracks` is frames x 2J.
// `keep_going` is polled between frames (false stops early).
std::vector<IkFrame> SolveTrial(const CaterpillarModel& m, const Eigen::MatrixXd& tracks, const IkOptions& o,
                                const std::function<bool(int)>& keep_going = {});

// Rank of the marker Jacobian at z: 2 + 2n when the markers determine every link.
int MarkerRank(const CaterpillarModel& m, const Eigen::VectorXd& z);

}  // namespace modeshaper::caterpillar
