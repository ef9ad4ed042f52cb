#include <firn/tool.hpp>

#include <algorithm>
#include <cmath>

namespace firn {

void ToolMotion::validate(const std::string& tool) const {
  const std::string where = "tool '" + tool + "'" + (name.empty() ? "" : " stage '" + name + "'");
  if (!(duration > 0)) throw Error(where + ": duration must be > 0 s");
  if (!velocity.allFinite() || !angular_velocity.allFinite()) throw Error(where + ": velocity is not finite");
  if (kind == Kind::servo) {
    if (!(axis.norm() > 0) || !axis.allFinite()) throw Error(where + ": servo axis must be a non-zero vector");
    if (!std::isfinite(target_force) || target_force == 0.0)
      throw Error(where + ": servo target force must be finite and not zero");
    if (!(max_speed > 0) || !std::isfinite(max_speed)) throw Error(where + ": servo max_speed must be > 0 m/s");
    if (gain < 0 || !std::isfinite(gain)) throw Error(where + ": servo gain must be >= 0 m/(s N)");
  }
}

void Tool::set_motion(std::vector<ToolMotion> stages, double now) {
  for (auto& s : stages) {
    s.validate(name);
    if (s.kind == ToolMotion::Kind::servo) s.axis.normalize();
  }
  stages_ = std::move(stages);
  stage_ = 0;
  stage_start_ = now;
}

double Tool::reach_from_pivot() const {
  if (reach_ < 0) {
    reach_ = 0.0;
    for (const Vec3& v : mesh.vertices()) reach_ = std::max(reach_, (v - pivot_body).norm());
  }
  return reach_;
}

double Tool::top_speed(double now) const {
  double top = velocity_.norm() + angular_velocity_.norm() * reach_from_pivot();
  // Functions of time are read for the running stage only (a later stage's function
  // may not expect to be called before its time); constants for every stage.
  for (std::size_t k = stage_; k < stages_.size(); ++k) {
    const ToolMotion& m = stages_[k];
    const bool running = k == stage_;
    const Vec3 v = m.velocity_of_time ? (running ? m.velocity_of_time(now) : Vec3::Zero()) : m.velocity;
    const Vec3 w = m.angular_velocity_of_time ? (running ? m.angular_velocity_of_time(now) : Vec3::Zero())
                                              : m.angular_velocity;
    const double along = m.kind == ToolMotion::Kind::servo ? m.max_speed : 0.0;
    top = std::max(top, along + v.norm() + w.norm() * reach_from_pivot());
  }
  return top;
}

void Tool::update_velocity(double time) {
  // Stages end at their start + duration; a step counts in the stage it starts in.
  while (stage_ < stages_.size() && time >= stage_start_ + stages_[stage_].duration * (1.0 - 1e-12)) {
    stage_start_ += stages_[stage_].duration;
    ++stage_;
  }
  if (stage_ >= stages_.size()) {
    velocity_.setZero();
    angular_velocity_.setZero();
    return;
  }
  const ToolMotion& m = stages_[stage_];
  if (m.kind == ToolMotion::Kind::servo) {
    // The tool pushes the particles along the axis with -force . axis.
    const double pushed = -force.dot(m.axis);
    const double speed = std::clamp(m.servo_gain() * (m.target_force - pushed), -m.max_speed, m.max_speed);
    // The stage's velocity across the axis rides along (a lid that follows a shear frame).
    const Vec3 across = m.velocity_of_time ? m.velocity_of_time(time) : m.velocity;
    velocity_ = speed * m.axis + (across - across.dot(m.axis) * m.axis);
    angular_velocity_ = m.angular_velocity_of_time ? m.angular_velocity_of_time(time) : m.angular_velocity;
  } else {
    velocity_ = m.velocity_of_time ? m.velocity_of_time(time) : m.velocity;
    angular_velocity_ = m.angular_velocity_of_time ? m.angular_velocity_of_time(time) : m.angular_velocity;
  }
  if (!velocity_.allFinite() || !angular_velocity_.allFinite())
    throw Error("tool '" + name + "': its velocity at t = " + std::to_string(time) + " s is not finite");
}

double Tool::advance(double dt) {
  const Vec3 pivot_before = pivot();
  const double turn = angular_velocity_.norm() * dt;
  if (turn > 0) {
    orientation = Eigen::Quaterniond(Eigen::AngleAxisd(turn, angular_velocity_.normalized())) * orientation;
    orientation.normalize();
  }
  position = pivot_before + velocity_ * dt - orientation * pivot_body;
  return velocity_.norm() * dt + turn * reach_from_pivot();
}

ForceMeans Tool::means_since(ForceMark& mark) const {
  const std::int64_t steps = summed_steps - mark.steps;
  ForceMeans means{force, torque, std::max<std::int64_t>(steps, 0)};
  if (steps > 0) {
    means.force = (force_sum - mark.force_sum) / static_cast<double>(steps);
    means.torque = (torque_sum - mark.torque_sum) / static_cast<double>(steps);
  }
  mark = ForceMark{force_sum, torque_sum, summed_steps};
  return means;
}

void Tool::reset_means() {
  force_sum.setZero();
  torque_sum.setZero();
  summed_steps = 0;
}

std::vector<Vec3> Tool::mean_triangle_forces() const {
  std::vector<Vec3> mean(triangle_force_sum.size(), Vec3::Zero());
  if (triangle_steps > 0)
    for (std::size_t t = 0; t < mean.size(); ++t) mean[t] = triangle_force_sum[t] / static_cast<double>(triangle_steps);
  return mean;
}

void Tool::reset_triangle_forces() {
  triangle_force_sum.assign(mesh.triangle_count(), Vec3::Zero());
  triangle_steps = 0;
}

}  // namespace firn

namespace firn {

void Tool::write_state(StateWriter& out) const {
  out.tag("tool");
  out.text(name);
  out.value(position);
  out.value(orientation.coeffs().eval());
  out.value<std::uint64_t>(stages_.size());
  for (const ToolMotion& m : stages_) {
    out.value(m.kind);
    out.text(m.name);
    out.value(m.duration);
    out.value(m.velocity);
    out.value(m.angular_velocity);
    out.value(m.axis);
    out.value(m.target_force);
    out.value(m.max_speed);
    out.value(m.gain);
    out.value(static_cast<std::uint8_t>(m.velocity_of_time ? 1 : 0));
    out.value(static_cast<std::uint8_t>(m.angular_velocity_of_time ? 1 : 0));
  }
  out.value<std::uint64_t>(stage_);
  out.value(stage_start_);
  out.value(velocity_);
  out.value(angular_velocity_);
  out.value(force);
  out.value(torque);
  out.value(force_sum);
  out.value(torque_sum);
  out.value(summed_steps);
  out.array(triangle_force_sum);
  out.value(triangle_steps);
}

void Tool::read_state(StateReader& in) {
  in.tag("tool");
  const std::string saved_name = in.text();
  if (saved_name != name) in.fail("tool '" + saved_name + "' where the simulation has '" + name + "'");
  in.value(position);
  orientation.coeffs() = in.value<Eigen::Vector4d>();
  const auto count = in.value<std::uint64_t>();
  std::vector<ToolMotion> stages(count);
  for (std::size_t k = 0; k < count; ++k) {
    ToolMotion& m = stages[k];
    in.value(m.kind);
    m.name = in.text();
    in.value(m.duration);
    in.value(m.velocity);
    in.value(m.angular_velocity);
    in.value(m.axis);
    in.value(m.target_force);
    in.value(m.max_speed);
    in.value(m.gain);
    const bool velocity_function = in.value<std::uint8_t>() != 0, angular_function = in.value<std::uint8_t>() != 0;
    if (velocity_function || angular_function) {
      // Functions live in the scene: the replayed scene made the same stage.
      const bool same = k < stages_.size() && static_cast<bool>(stages_[k].velocity_of_time) == velocity_function &&
                        static_cast<bool>(stages_[k].angular_velocity_of_time) == angular_function;
      if (!same)
        throw Error("tool '" + name + "': its stage " + std::to_string(k + 1) +
                    " moves by a function of time that was not set up again before this run (a motion "
                    "set by a function inside a callback cannot be resumed)");
      m.velocity_of_time = stages_[k].velocity_of_time;
      m.angular_velocity_of_time = stages_[k].angular_velocity_of_time;
    }
  }
  stages_ = std::move(stages);
  stage_ = in.value<std::uint64_t>();
  in.value(stage_start_);
  in.value(velocity_);
  in.value(angular_velocity_);
  in.value(force);
  in.value(torque);
  in.value(force_sum);
  in.value(torque_sum);
  in.value(summed_steps);
  in.array(triangle_force_sum);
  in.value(triangle_steps);
  reach_ = -1.0;
}

}  // namespace firn
