#pragma once
/// @file
/// Kinematics of Minitaur's symmetric five-bar leg and its virtual spring leg
/// (seed 002, section 2.2 and Appendix A; geometry re-derived here because the
/// Appendix is garbled).
///
/// Conventions (SI units), written once here:
///  - motor angles q1, q2 (rad) are measured from the torso's +x axis (forward
///    along the body mid-line) clockwise: the upper link i points from the hip
///    along the world angle q3 - q_i, where q3 is the torso pitch (counter-
///    clockwise positive). At the thesis' gait q1 ~ pi (link 1 points backwards)
///    and q2 ~ 0.1 (link 2 points forwards and slightly down).
///  - links: upper links of length l_u = upper from the hip to the knees K1, K2;
///    lower links of length l_l = lower from the knees to their joint E; the foot
///    F extends the lower link of knee 1 by l_f = foot beyond E.
///  - virtual leg: length l_v = |F - H| and angle theta_v of the toe-to-hip vector
///    H - F from the ground's +x axis (pi/2 is vertical; the convention of the
///    touchdown angles theta_td of (4.1)). theta_v = q3 + phi(q1, q2), where phi is
///    the angle relative to the torso.
///
/// Geometry (derived from the figure). With psi = (q1 - q2)/2 (half the spread of
/// the upper links) and b = -(q1 + q2)/2 (their bisector, torso frame), the knees
/// are K_i = l_u e(-q_i), their midpoint is l_u cos(psi) e(b), and the lower links
/// meet on the bisector at E = rho e(b), rho = l_u cos(psi) + sqrt(l_l^2 - l_u^2
/// sin^2(psi)); the foot is F = K1 + kappa (E - K1), kappa = 1 + l_f / l_l.
/// In the triangle hip-knee1-foot the angle at the knee is
///   beta = (q2 - q1)/2 + pi/2 + acos((l_u/l_l) cos((q2 - q1)/2 + pi/2)),
/// so l_v^2 = (l_l + l_f)^2 + l_u^2 - 2 l_u (l_l + l_f) cos(beta) (Appendix A,
/// the l_v line, with its misplaced square root and factor 2 restored), and
///   theta_v = q3 - (q1 + q2)/2 + 3 pi/2 - acos((l_u/l_l) sin((q1 - q2)/2))
///             - asin(l_u sin(beta) / l_v)
/// (Appendix A, the theta_v line, restored the same way). Both readings are
/// tested against the vector form used here.
#include <cmath>

#include <Eigen/Dense>

namespace stridemap {

/// Virtual leg coordinates of one five-bar leg.
struct VirtualLeg {
  double length = 0.0;  ///< l_v, m
  double angle = 0.0;   ///< phi = theta_v - q3, rad (leg angle relative to the torso)
};

/// Minitaur's five-bar leg (Table 2.2: l_u = 0.1, l_l = 0.2, l_f = 0.025 m).
struct FiveBarLeg {
  double upper = 0.1;   ///< l_u, m
  double lower = 0.2;   ///< l_l, m
  double foot = 0.025;  ///< l_f, m

  /// Throws InvalidArgument naming the first invalid length: each must lie in
  /// [1e-6, 1e3] m (a leg, not a molecule or a bridge), and upper < lower.
  void validate() const;

  /// Foot minus hip in the torso frame, F(q1, q2) (see the file comment), and its
  /// derivatives dF/dq1, dF/dq2. Templated on the scalar so the models can
  /// differentiate through it.
  template <class T>
  void foot_in_body(const T& q1, const T& q2, Eigen::Matrix<T, 2, 1>& F,
                    Eigen::Matrix<T, 2, 1>& F1, Eigen::Matrix<T, 2, 1>& F2) const {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const double kappa = 1.0 + foot / lower;
    const T psi = 0.5 * (q1 - q2), b = -0.5 * (q1 + q2);
    // s = sqrt(l_l^2 - l_u^2 sin^2 psi), written with the ratio l_u / l_l.
    const double ratio = upper / lower;
    const T r = ratio * sin(psi);
    const T root = sqrt(1.0 - r * r);
    const T s = lower * root;
    const T rho = upper * cos(psi) + s;
    const T rho_psi = -upper * sin(psi) * (1.0 + ratio * cos(psi) / root);
    Eigen::Matrix<T, 2, 1> e1, e1p, eb, ebp;
    e1 << cos(-q1), sin(-q1);
    e1p << -sin(-q1), cos(-q1);
    eb << cos(b), sin(b);
    ebp << -sin(b), cos(b);
    F = (1.0 - kappa) * upper * e1 + kappa * rho * eb;
    F1 = -(1.0 - kappa) * upper * e1p + kappa * (0.5 * rho_psi * eb - 0.5 * rho * ebp);
    F2 = kappa * (-0.5 * rho_psi * eb - 0.5 * rho * ebp);
  }

  /// Inverse kinematics (templated): motor angles (q1, q2) of the virtual leg
  /// (l_v, phi). From the triangle hip-knee1-foot, cos(beta) = ((l_l + l_f)^2 +
  /// l_u^2 - l_v^2) / (2 l_u (l_l + l_f)); the foot lies at the angle
  /// eta = atan2((l_l + l_f) sin beta, l_u - (l_l + l_f) cos beta) from link 1 and E at
  /// psi = atan2(l_l sin beta, l_u - l_l cos beta); so q1 = eta - phi + pi and
  /// q2 = q1 - 2 psi. The caller checks reachability (reachable()). The arguments
  /// of atan2 are of exactly type T, so that for T = ad::AD the fixed-storage
  /// overload of core/autodiff.hpp (included by the caller) is chosen.
  template <class T>
  void inverse_t(const T& lv, const T& phi, T& q1, T& q2) const {
    using std::acos;
    using std::atan2;
    using std::cos;
    using std::sin;
    const double lf = lower + foot;
    const T cb = (lf * lf + upper * upper - lv * lv) / (2.0 * upper * lf);
    const T beta = acos(cb);
    const T eta = atan2(T(lf * sin(beta)), T(upper - lf * cos(beta)));
    const T psi = atan2(T(lower * sin(beta)), T(upper - lower * cos(beta)));
    q1 = eta - phi + M_PI;
    q2 = q1 - 2.0 * psi;
  }

  /// Shortest and longest virtual leg, l_l + l_f -+ l_u.
  double min_length() const { return lower + foot - upper; }
  double max_length() const { return lower + foot + upper; }
  bool reachable(double lv) const { return lv > min_length() && lv < max_length(); }

  /// Forward kinematics (2.1): (l_v, phi) of the motor angles. The public
  /// functions below throw InvalidArgument naming a non-finite argument.
  VirtualLeg forward(double q1, double q2) const;
  /// Jacobian d(l_v, theta_v)/d(q1, q2, q3) (2x3, the leg's block of J(q) in
  /// (2.1)); the q3 column is (0, 1).
  Eigen::Matrix<double, 2, 3> jacobian(double q1, double q2) const;
  /// Inverse kinematics; throws InvalidArgument("length") outside
  /// (min_length, max_length).
  Eigen::Vector2d inverse(double length, double angle) const;
  /// Torque map (2.2): motor torques tau = J^T F for the generalised leg forces
  /// F = (F_l, F_theta): the axial force (N, along the leg, extending positive)
  /// and the torque about the leg angle (N m). Returns (tau1, tau2).
  Eigen::Vector2d motor_torques(double q1, double q2, double axial_force, double leg_torque) const;
};

}  // namespace stridemap
