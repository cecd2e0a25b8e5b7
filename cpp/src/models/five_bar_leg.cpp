#include "stridemap/models/five_bar_leg.hpp"

#include <string>

#include "stridemap/core/errors.hpp"

namespace stridemap {

void FiveBarLeg::validate() const {
  const char* names[] = {"upper_link", "lower_link", "foot_extension"};
  const double v[] = {upper, lower, foot};
  for (int i = 0; i < 3; ++i)
    if (!(v[i] >= 1e-6 && v[i] <= 1e3))
      throw InvalidArgument(names[i], "must lie in [1e-6, 1e3] m, got " + format_value(v[i]));
  if (!(upper < lower))
    throw InvalidArgument("upper_link", "must be shorter than lower_link (the lower links must meet)");
}

namespace {
void check_angles(double q1, double q2) {
  if (!std::isfinite(q1)) throw InvalidArgument("q1", "must be finite");
  if (!std::isfinite(q2)) throw InvalidArgument("q2", "must be finite");
}
}  // namespace

VirtualLeg FiveBarLeg::forward(double q1, double q2) const {
  check_angles(q1, q2);
  Eigen::Vector2d F, F1, F2;
  foot_in_body(q1, q2, F, F1, F2);
  return {F.norm(), std::atan2(-F.y(), -F.x())};
}

Eigen::Matrix<double, 2, 3> FiveBarLeg::jacobian(double q1, double q2) const {
  check_angles(q1, q2);
  Eigen::Vector2d F, F1, F2;
  foot_in_body(q1, q2, F, F1, F2);
  const double l = F.norm();
  const Eigen::Vector2d u = F / l;
  // dl = u . dF; d atan2(Fy, Fx) = (u x dF) / l (the same for -F); in terms of the
  // unit vector u so that tiny legs do not underflow l^2.
  Eigen::Matrix<double, 2, 3> J;
  J << u.dot(F1), u.dot(F2), 0.0, (u.x() * F1.y() - u.y() * F1.x()) / l,
      (u.x() * F2.y() - u.y() * F2.x()) / l, 1.0;
  return J;
}

Eigen::Vector2d FiveBarLeg::inverse(double length, double angle) const {
  if (!std::isfinite(length) || !reachable(length))
    throw InvalidArgument("length", "must lie in (" + std::to_string(min_length()) + ", " +
                                        std::to_string(max_length()) + ") m, got " +
                                        std::to_string(length));
  if (!std::isfinite(angle)) throw InvalidArgument("angle", "must be finite");
  double q1, q2;
  inverse_t(length, angle, q1, q2);
  return {q1, q2};
}

Eigen::Vector2d FiveBarLeg::motor_torques(double q1, double q2, double axial_force,
                                          double leg_torque) const {
  if (!std::isfinite(axial_force)) throw InvalidArgument("axial_force", "must be finite");
  if (!std::isfinite(leg_torque)) throw InvalidArgument("leg_torque", "must be finite");
  const Eigen::Matrix2d J = jacobian(q1, q2).leftCols(2);
  return J.transpose() * Eigen::Vector2d(axial_force, leg_torque);
}

}  // namespace stridemap
