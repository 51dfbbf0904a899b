#pragma once
// Rigid motion of a wall part: at rest, rotating about an axis, translating, or a servo (the stamp)
// that moves along its axis until the measured contact force equals a target. Parts are queried in
// their body frame: world = R (body - origin) + origin + shift.
#include <meltsim/geometry/types.hpp>

#include <Eigen/Geometry>

#include <limits>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::dem {

using geometry::Vec3;

class RigidMotion {
 public:
  enum class Kind { fixed, rotate, translate, servo };

  static RigidMotion fixed() { return {}; }
  static RigidMotion rotate(const Vec3& axis, const Vec3& origin, double rpm);
  static RigidMotion translate(const Vec3& velocity);
  // `direction`: where the servo pushes (unit); force: target (N), max_speed (m/s); stroke: how far
  // (m) it may travel along `direction` before it meets its end stop (the stamp, the ring).
  static RigidMotion servo(const Vec3& direction, double force, double max_speed,
                           double stroke = std::numeric_limits<double>::infinity());

  Kind kind() const { return kind_; }
  bool moving() const { return kind_ != Kind::fixed; }
  // Advances the motion by dt. `load` is the force the particles exert on the part (servo input).
  void advance(double dt, const Vec3& load);

  Vec3 to_body(const Vec3& world) const { return rotation_.transpose() * (world - origin_ - shift_) + origin_; }
  Vec3 to_world_direction(const Vec3& body) const { return rotation_ * body; }
  Vec3 to_world(const Vec3& body) const { return rotation_ * (body - origin_) + origin_ + shift_; }
  // Velocity of the part's material point now at `world`, and the part's angular velocity.
  Vec3 velocity_at(const Vec3& world) const;
  Vec3 angular_velocity() const { return kind_ == Kind::rotate ? Vec3(omega_ * axis_) : Vec3::Zero(); }

  double angle() const { return angle_; }                // rad, rotation so far
  const Vec3& shift() const { return shift_; }           // m, translation so far
  double servo_force() const { return measured_; }       // N, last measured force along the push direction
  double servo_speed() const { return speed_; }          // m/s, along the push direction
  double target_force() const { return target_; }
  bool at_end_stop() const { return kind_ == Kind::servo && shift_.dot(axis_) >= stroke_; }
  const Vec3& axis() const { return axis_; }
  const Vec3& origin() const { return origin_; }         // a point on the rotation axis
  // Saves or restores where the motion is (angle, shift, rotation, servo speed and force).
  void checkpoint(StateArchive& ar);

 private:
  Kind kind_ = Kind::fixed;
  Vec3 axis_ = Vec3::UnitZ(), origin_ = Vec3::Zero(), velocity_ = Vec3::Zero(), shift_ = Vec3::Zero();
  double omega_ = 0, angle_ = 0;
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  double target_ = 0, max_speed_ = 0, speed_ = 0, measured_ = 0;
  double stroke_ = std::numeric_limits<double>::infinity();
};

}  // namespace meltsim::solver::dem
