#pragma once
// Synthetic crawl: a posterior-to-anterior travelling wave of segment lifts (Figure 15), from
// which marker tracks and ground reactions are produced with a known internal-force
// distribution, so that inverse kinematics and inverse dynamics can be checked end to end.
//
// Joint k (0..n) swings during gait phases [o_k, o_k + d) with o_k = wave_span * k / n: it moves
// forward by step_length along a minimum-jerk ramp and lifts by lift_height on a C2 bump; in
// stance it stays put (the proleg grips). The motion is C2, so exact accelerations are known.
// Ground reactions are the solution of the inverse-dynamics conditions (eq. 14) on the exact
// kinematics with the thorax force F_n free and a prior that differs from the analysis' default:
// every link's weight goes to the nearest gripping proleg, plus an optional tension of
// self_stress body weights between the outermost gripping prolegs (invisible to any
// inverse-dynamics analysis, since it is in the null space of A).
#include <cstdint>

#include <Eigen/Dense>

#include "modeshaper/caterpillar/inverse_dynamics.h"
#include "modeshaper/caterpillar/model.h"
#include "modeshaper/caterpillar/trial.h"

namespace modeshaper::caterpillar {

struct CrawlOptions {
  double period = 3.54;        // s (354 frames at 100 Hz, as the thesis' trial)
  double sample_rate = 100;    // Hz
  int frames = 354;
  double step_length = 0.006;  // m advanced by every joint per period
  double lift_height = 0.003;  // m
  double body_height = 0.003;  // m: height of the body axis over the ground in stance
  double swing_fraction = 0.35;// of the period, per joint
  double wave_span = 0.55;     // gait-phase delay from joint 0 to joint n
  double start_phase = 0.0;    // gait phase at the first frame
  double marker_noise = 0;     // m, standard deviation per coordinate
  double force_noise = 0;      // body weights, standard deviation on measured stance reactions
  double self_stress = 0;      // body weights of tension between the outermost gripping prolegs
  std::uint64_t seed = 1;
};

struct Crawl {
  Trial trial;                           // noisy markers, measured reactions, stance
  ContactTemplate contacts;              // the template the stance came from
  Eigen::MatrixXd configurations;        // frames x (2 + 2n), exact
  Kinematics kinematics;                 // exact poses and accelerations
  std::vector<Eigen::VectorXd> forces;   // exact u per frame
  Eigen::MatrixXd true_reactions;        // frames x 2P, before force noise
  int active_constraint_frames = 0;      // frames where an inequality of eq. 14 was active
};

// Throws nothing; options must be valid (see the kind's validation).
Crawl GenerateCrawl(const CaterpillarModel& m, const CrawlOptions& o, const IdOptions& rules);

}  // namespace modeshaper::caterpillar
