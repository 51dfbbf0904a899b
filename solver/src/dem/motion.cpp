#include <meltsim/solver/dem/motion.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <vector>

#include <algorithm>
#include <numbers>

namespace meltsim::solver::dem {

RigidMotion RigidMotion::rotate(const Vec3& axis, const Vec3& origin, double rpm) {
  RigidMotion m;
  m.kind_ = Kind::rotate;
  m.axis_ = axis.normalized();
  m.origin_ = origin;
  m.omega_ = rpm * 2 * std::numbers::pi / 60;
  return m;
}

RigidMotion RigidMotion::translate(const Vec3& velocity) {
  RigidMotion m;
  m.kind_ = Kind::translate;
  m.velocity_ = velocity;
  return m;
}

RigidMotion RigidMotion::servo(const Vec3& direction, double force, double max_speed, double stroke) {
  RigidMotion m;
  m.kind_ = Kind::servo;
  m.axis_ = direction.normalized();
  m.target_ = force;
  m.max_speed_ = max_speed;
  m.stroke_ = stroke;
  return m;
}

void RigidMotion::advance(double dt, const Vec3& load) {
  switch (kind_) {
    case Kind::fixed:
      return;
    case Kind::rotate:
      angle_ += omega_ * dt;
      rotation_ = Eigen::AngleAxisd(angle_, axis_).toRotationMatrix();
      return;
    case Kind::translate:
      shift_ += velocity_ * dt;
      return;
    case Kind::servo: {
      // The particles push back against the push direction. Speed proportional to the relative force
      // error (full speed at 20 % error, relative to the target or 1 N): a velocity that integrates to position acts as an integral
      // controller on the force, so the force settles at the target with no steady error.
      measured_ = -load.dot(axis_);
      const double error = (target_ - measured_) / std::max(target_, 1.0);  // a 0 N target holds still
      speed_ = max_speed_ * std::clamp(5.0 * error, -1.0, 1.0);
      // The end stop: once the bed under it is gone, the servo rests on its stop (the stamp on the
      // ring) instead of pushing through.
      const double travel = shift_.dot(axis_);
      if (speed_ > 0 && travel + speed_ * dt > stroke_) speed_ = std::max(0.0, stroke_ - travel) / dt;
      shift_ += axis_ * (speed_ * dt);
      return;
    }
  }
}

Vec3 RigidMotion::velocity_at(const Vec3& world) const {
  switch (kind_) {
    case Kind::rotate:
      return omega_ * axis_.cross(world - origin_);
    case Kind::translate:
      return velocity_;
    case Kind::servo:
      return axis_ * speed_;
    default:
      return Vec3::Zero();
  }
}

void RigidMotion::checkpoint(StateArchive& ar) {
  ar.value("angle", angle_);
  std::vector<double> shift{shift_.x(), shift_.y(), shift_.z()};
  std::vector<double> rotation(rotation_.data(), rotation_.data() + 9);
  ar.array("shift", shift), ar.array("rotation", rotation);
  ar.value("speed", speed_), ar.value("measured", measured_);
  if (ar.loading()) {
    if (shift.size() != 3 || rotation.size() != 9) throw std::runtime_error("checkpoint: a wall motion is malformed");
    shift_ = Vec3(shift[0], shift[1], shift[2]);
    for (int k = 0; k < 9; ++k) rotation_.data()[k] = rotation[k];
  }
}

}  // namespace meltsim::solver::dem
