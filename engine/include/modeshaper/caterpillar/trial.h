#pragma once
// A recorded (or synthetic) trial and the whole analysis of chapter II on it: inverse
// kinematics per frame, smoothed inertial terms, inverse dynamics per frame, and the figures of
// Figures 11-14 and eq. 16.
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/caterpillar/inverse_dynamics.h"
#include "modeshaper/caterpillar/inverse_kinematics.h"
#include "modeshaper/caterpillar/model.h"

namespace modeshaper::caterpillar {

// A proleg's swing phases as fractions of the gait period (the standard kinematics template).
// An interval [start, end) may wrap past 1.
struct SwingInterval {
  double start = 0, end = 0;
};

struct ContactTemplate {
  double period = 0;                 // s
  double phase_at_first_frame = 0;   // gait fraction at times(0)
  std::vector<std::vector<SwingInterval>> swing;  // per proleg
};

// stance[f][p] for frame times `times`.
std::vector<std::vector<bool>> StanceFromTemplate(const ContactTemplate& c, const Eigen::VectorXd& times);

struct Trial {
  double sample_rate = 0;           // Hz, uniform
  Eigen::VectorXd times;            // frames
  Eigen::MatrixXd markers;          // frames x 2J: x_1, y_1, x_2, y_2, ... (m)
  Eigen::MatrixXd reactions;        // frames x 2P measured ground reactions per proleg (N)
  std::vector<std::vector<bool>> stance;  // frames x P
  int Frames() const { return static_cast<int>(times.size()); }
};

struct SmoothingOptions {
  int window = 21;   // samples
  int order = 3;
};

struct AnalysisOptions {
  IkOptions ik;
  IdOptions id;
  SmoothingOptions smoothing;
};

// Inertial terms per frame.
struct Kinematics {
  std::vector<Pose> poses;
  Eigen::MatrixXd acceleration;          // frames x 2n: (ax, ay) per link centre
  Eigen::MatrixXd angular_acceleration;  // frames x n
};

struct DynamicsSeries {
  DynamicsMode mode = DynamicsMode::kQuasiStatic;
  std::vector<IdFrame> frames;
  Eigen::MatrixXd reactions;   // frames x 2P computed (x, y per proleg)
  Eigen::MatrixXd axial, shear, torque;  // frames x n, joints 1..n (axial > 0: compression)
  Eigen::MatrixXd boundary;    // frames x 4: F_n x, y, axial, shear (Figure 14)
  Eigen::MatrixXd correlation; // P x 2: eq. 16 per proleg, x and y (NaN if undefined)
  double max_residual = 0;     // largest scaled equilibrium residual
  double max_inertial_x = 0, max_inertial_y = 0;  // max |sum_k M_k a_k| / body weight
  double max_link_inertial = 0;                   // max over links of |M_k a_k| / body weight
};

Kinematics KinematicsOf(const CaterpillarModel& m, const Trial& t, const std::vector<IkFrame>& ik,
                        const SmoothingOptions& s, bool with_inertia);

DynamicsSeries SolveDynamics(const CaterpillarModel& m, const Trial& t, const Kinematics& k, const IdOptions& o,
                             const std::function<bool(int)>& keep_going = {});

// The stance check the kinds apply before any numerics: the frame index of the first frame with
// no proleg in stance, or -1.
int FirstAirborneFrame(const std::vector<std::vector<bool>>& stance);

}  // namespace modeshaper::caterpillar
