#include "modeshaper/caterpillar/model.h"

namespace modeshaper::caterpillar {
namespace {

// d u_par / d theta.
Eigen::Vector2d AxialDerivative(double theta) { return {-std::sin(theta), std::cos(theta)}; }

int LengthIndex(int link) { return 2 * link; }      // link is 1-based
int AngleIndex(int link) { return 2 * link + 1; }

// Jacobian of joint p_j (2 x nz), eq. 6.
void AddJointJacobian(const CaterpillarModel& m, const Eigen::VectorXd& z, int joint,
                      Eigen::Ref<Eigen::MatrixXd> rows) {
  rows.col(0) += Eigen::Vector2d(1, 0);
  rows.col(1) += Eigen::Vector2d(0, 1);
  const double sign = joint == 0 ? -0.5 : 0.5;
  rows.col(LengthIndex(1)) += sign * AxialUnit(z(AngleIndex(1)));
  rows.col(AngleIndex(1)) += sign * z(LengthIndex(1)) * AxialDerivative(z(AngleIndex(1)));
  for (int k = 2; k <= joint && k <= m.LinkCount(); ++k) {
    rows.col(LengthIndex(k)) += AxialUnit(z(AngleIndex(k)));
    rows.col(AngleIndex(k)) += z(LengthIndex(k)) * AxialDerivative(z(AngleIndex(k)));
  }
}

}  // namespace

double CaterpillarModel::TotalMass() const {
  double total = 0;
  for (const Link& l : links) total += l.mass;
  return total;
}

CaterpillarModel ManducaModel() {
  // Table IV, listed there from link 12 down to link 1.
  static constexpr double kMass[12] = {0.00024763, 0.00019763, 0.00031168, 0.00031168,
                                       0.0003836,  0.0003836,  0.00041102, 0.00041102,
                                       0.00041102, 0.00041102, 0.0003836,  0.0003836};
  static constexpr double kInertia[12] = {2.588e-9, 2.059e-9, 2.915e-9, 2.915e-9,
                                          3.708e-9, 3.708e-9, 3.973e-9, 3.973e-9,
                                          3.973e-9, 3.973e-9, 3.708e-9, 3.708e-9};
  static constexpr double kLength[12] = {0.0085, 0.0085, 0.0085, 0.0085, 0.0085, 0.0085,
                                         0.0077, 0.0077, 0.0077, 0.0084, 0.0084, 0.0084};
  CaterpillarModel m;
  for (int i = 0; i < 12; ++i) m.links.push_back({kMass[i], kInertia[i], kLength[i]});
  m.prolegs = ManducaProlegs(0.003);
  m.markers = DefaultMarkers(12);
  return m;
}

std::vector<Proleg> ManducaProlegs(double offset) {
  return {{"TP", 0, offset}, {"A6", 5, offset}, {"A5", 7, offset}, {"A4", 9, offset}, {"A3", 11, offset}};
}

std::vector<Marker> DefaultMarkers(int links) {
  std::vector<Marker> out;
  // One dorsal marker over every joint (intersegmental folds): 13 markers for 12 links. A marker
  // in mid-link leaves a zig-zag of link angles nearly unobserved (it is seen only through h).
  out.push_back({"J0", 1, 1.0, -0.002});
  for (int k = 1; k <= links; ++k) out.push_back({"J" + std::to_string(k), k, 0.0, -0.002});
  return out;
}

Pose PoseOf(const CaterpillarModel& m, const Eigen::VectorXd& z) {
  const int n = m.LinkCount();
  Pose p;
  p.lengths.resize(n);
  p.angles.resize(n);
  for (int k = 1; k <= n; ++k) {
    p.lengths(k - 1) = z(LengthIndex(k));
    p.angles(k - 1) = z(AngleIndex(k));
  }
  p.joints.resize(2, n + 1);
  const Eigen::Vector2d x1(z(0), z(1));
  const Eigen::Vector2d half = 0.5 * p.lengths(0) * AxialUnit(p.angles(0));
  p.joints.col(0) = x1 - half;
  p.joints.col(1) = x1 + half;
  for (int k = 2; k <= n; ++k) {
    p.joints.col(k) = p.joints.col(k - 1) + p.lengths(k - 1) * AxialUnit(p.angles(k - 1));
  }
  p.centres = 0.5 * (p.joints.leftCols(n) + p.joints.rightCols(n));
  return p;
}

Eigen::VectorXd ConfigurationFromJoints(const Eigen::Matrix2Xd& joints) {
  const int n = static_cast<int>(joints.cols()) - 1;
  Eigen::VectorXd z(2 + 2 * n);
  const Eigen::Vector2d centre = 0.5 * (joints.col(0) + joints.col(1));
  z(0) = centre.x();
  z(1) = centre.y();
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector2d d = joints.col(k) - joints.col(k - 1);
    z(LengthIndex(k)) = d.norm();
    z(AngleIndex(k)) = std::atan2(d.y(), d.x());
  }
  return z;
}

Eigen::VectorXd MarkerPositions(const CaterpillarModel& m, const Eigen::VectorXd& z) {
  const Pose pose = PoseOf(m, z);
  Eigen::VectorXd t(2 * m.markers.size());
  for (std::size_t j = 0; j < m.markers.size(); ++j) {
    const Marker& mk = m.markers[j];
    const int n = mk.link;
    const double th = pose.angles(n - 1), len = pose.lengths(n - 1);
    // eq. (5) with w_j = Delta_j L_n (eq. 7).
    t.segment<2>(2 * static_cast<Eigen::Index>(j)) =
        pose.joints.col(n) - AxialUnit(th) * len * mk.axial_fraction + PerpUnit(th) * mk.transverse_offset;
  }
  return t;
}

Eigen::MatrixXd MarkerJacobian(const CaterpillarModel& m, const Eigen::VectorXd& z) {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(2 * static_cast<Eigen::Index>(m.markers.size()), z.size());
  for (std::size_t j = 0; j < m.markers.size(); ++j) {
    const Marker& mk = m.markers[j];
    const int n = mk.link;
    auto rows = jac.middleRows(2 * static_cast<Eigen::Index>(j), 2);
    AddJointJacobian(m, z, n, rows);
    const double th = z(AngleIndex(n)), len = z(LengthIndex(n));
    rows.col(LengthIndex(n)) += -mk.axial_fraction * AxialUnit(th);
    // d u_perp / d theta = u_par.
    rows.col(AngleIndex(n)) += -len * mk.axial_fraction * AxialDerivative(th) + mk.transverse_offset * AxialUnit(th);
  }
  return jac;
}

Eigen::MatrixXd JointHeightJacobian(const CaterpillarModel& m, const Eigen::VectorXd& z) {
  const int n = m.LinkCount();
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(n + 1, z.size());
  Eigen::MatrixXd rows(2, z.size());
  for (int k = 0; k <= n; ++k) {
    rows.setZero();
    AddJointJacobian(m, z, k, rows);
    jac.row(k) = rows.row(1);
  }
  return jac;
}

}  // namespace modeshaper::caterpillar
