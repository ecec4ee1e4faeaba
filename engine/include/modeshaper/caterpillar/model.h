#pragma once
// The planar extensible-link caterpillar model of chapter II (eq. 1-10).
//
// Links 1..n run from posterior to anterior. Joint 0 is the free posterior end, joint k (1..n-1)
// joins links k and k+1, joint n is the abdomen/thorax boundary. Each link has its centre of mass
// at its midpoint, a length L_k and an angle theta_k to the inertial x axis, so the whole chain is
// described by z = [x_1, y_1, L_1, theta_1, L_2, theta_2, ..., L_n, theta_n] (2 + 2n variables;
// eq. 10 writes x_n for every link, but only link 1's centre is independent, as II.3.a states).
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::caterpillar {

struct Link {
  double mass = 0;        // kg
  double inertia = 0;     // kg m^2 about the centre of mass
  double length = 0;      // reference length, m
};

// A proleg grips the ground at joint `joint` (0..n-1). Its foot sits `offset` metres from the
// joint along u_perp of each adjacent link (eq. 2's H_n). At joint 0 the whole reaction acts on
// link 1 (R_0); at joint k >= 1 the proleg's total reaction 2 R_k is split equally between links
// k and k+1 (Figure 8).
struct Proleg {
  std::string name;
  int joint = 0;
  double offset = 0;
};

// Marker j on link n: t_j = p_n - u_par,n L_n Delta_j + u_perp,n h_j (eq. 5-7).
struct Marker {
  std::string name;
  int link = 1;                // 1-based
  double axial_fraction = 0;   // Delta_j: 0 at the anterior joint p_n, 1 at the posterior one
  double transverse_offset = 0;// h_j along u_perp = (sin theta, -cos theta): > 0 is ventral
};

struct CaterpillarModel {
  std::vector<Link> links;
  std::vector<Proleg> prolegs;
  std::vector<Marker> markers;
  double gravity = 9.81;       // m/s^2, acting along -y
  double ground_height = 0;    // joints stay at y >= ground_height (eq. 8)

  int LinkCount() const { return static_cast<int>(links.size()); }
  int ConfigurationSize() const { return 2 + 2 * LinkCount(); }
  // u = [R_0, F_1, T_1, R_1, ..., F_{n-1}, T_{n-1}, R_{n-1}, F_n, T_n] (eq. 11): 5n unknowns.
  int UnknownCount() const { return 5 * LinkCount(); }
  double TotalMass() const;
  double BodyWeight() const { return TotalMass() * gravity; }
};

// Appendix A (Table IV): the thesis' 12-link fifth-instar specimen, with prolegs TP, A6, A5, A4,
// A3 at joints 0, 5, 7, 9, 11 and the 13 default markers (one dorsal marker, h = -2 mm, over each
// joint p_0 .. p_12).
CaterpillarModel ManducaModel();
std::vector<Proleg> ManducaProlegs(double offset);
std::vector<Marker> DefaultMarkers(int links);

// Unit vectors of eq. 3 and 4.
inline Eigen::Vector2d AxialUnit(double theta) { return {std::cos(theta), std::sin(theta)}; }
inline Eigen::Vector2d PerpUnit(double theta) { return {std::sin(theta), -std::cos(theta)}; }

// Per-frame geometry derived from z.
struct Pose {
  Eigen::Matrix2Xd joints;     // 2 x (n+1): p_0 .. p_n (eq. 6)
  Eigen::Matrix2Xd centres;    // 2 x n: centre of mass of each link
  Eigen::VectorXd lengths;     // n
  Eigen::VectorXd angles;      // n
};

Pose PoseOf(const CaterpillarModel& m, const Eigen::VectorXd& z);
// z from the joint positions p_0..p_n (inverse of PoseOf).
Eigen::VectorXd ConfigurationFromJoints(const Eigen::Matrix2Xd& joints);

// Marker positions stacked [x_1, y_1, x_2, y_2, ...] and their Jacobian d t / d z.
Eigen::VectorXd MarkerPositions(const CaterpillarModel& m, const Eigen::VectorXd& z);
Eigen::MatrixXd MarkerJacobian(const CaterpillarModel& m, const Eigen::VectorXd& z);
// Heights y(p_k) of all joints and their Jacobian (rows k = 0..n).
Eigen::MatrixXd JointHeightJacobian(const CaterpillarModel& m, const Eigen::VectorXd& z);

}  // namespace modeshaper::caterpillar
