#pragma once
// Tools: rigid triangle meshes moved by the scene (prescribed velocity, a
// function of time, a sequence of stages, or a force servo). They meet the
// particles through the scene's contact law, and add up the force on them.
#include <firn/mesh.hpp>
#include <firn/state_stream.hpp>

#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace firn {

/// Where a reader of a tool's force sums last stopped: the start of its next averaging interval.
struct ForceMark {
  ForceMark() = default;  // the start of the run
  ForceMark(const Vec3& force, const Vec3& torque, std::int64_t at) : force_sum(force), torque_sum(torque), steps(at) {}
  Vec3 force_sum = Vec3::Zero(), torque_sum = Vec3::Zero();
  std::int64_t steps = 0;
};

/// Mean force and torque over an interval, and the steps it spans.
struct ForceMeans {
  Vec3 force, torque;
  std::int64_t steps;
};

/// One stage of a tool's motion. Velocities are those of the tool's pivot point;
/// the tool turns about the pivot at `angular_velocity`.
struct ToolMotion {
  enum class Kind { prescribed, servo };
  Kind kind = Kind::prescribed;
  std::string name;                                         ///< for messages ("compress", "shear", ...)
  double duration = std::numeric_limits<double>::infinity();  ///< s; the last stage may run forever
  Vec3 velocity = Vec3::Zero();                              ///< m/s
  Vec3 angular_velocity = Vec3::Zero();                      ///< rad/s
  /// Optional: velocities as functions of the simulated time (s), replacing the constants.
  std::function<Vec3(double)> velocity_of_time, angular_velocity_of_time;
  // Servo: moves along `axis` so that the force the tool exerts on the particles
  // along `axis` reaches `target_force`: v = clamp(gain (target - F), +-max_speed);
  // `velocity`'s part across the axis is added.
  Vec3 axis = Vec3::UnitZ();
  double target_force = 0.0;  ///< N
  double max_speed = 0.0;     ///< m/s
  double gain = 0.0;          ///< m/(s N); 0: max_speed / (2 |target_force|) (full speed at a 200 % error)

  double servo_gain() const { return gain > 0.0 ? gain : 0.5 * max_speed / std::abs(target_force); }
  /// Throws firn::Error naming the tool when the stage is inconsistent.
  void validate(const std::string& tool) const;
};

class Tool {
 public:
  std::string name;
  /// Vertices in the body frame; world position = position + orientation * vertex.
  TriangleMesh mesh;
  Index material = 0;
  Vec3 position = Vec3::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Vec3 pivot_body = Vec3::Zero();  ///< the point the tool turns about, body frame

  /// Replaces the motion with `stages`, the first starting at time `now`.
  void set_motion(std::vector<ToolMotion> stages, double now);
  const std::vector<ToolMotion>& stages() const { return stages_; }
  /// Index of the running stage; stages().size() when all have ended (the tool stands still).
  std::size_t stage() const { return stage_; }

  Vec3 pivot() const { return position + orientation * pivot_body; }
  Vec3 velocity() const { return velocity_; }                  ///< of the pivot, at the last step
  Vec3 angular_velocity() const { return angular_velocity_; }
  /// Velocity of the tool's material point at world position x.
  Vec3 surface_velocity(const Vec3& x) const { return velocity_ + angular_velocity_.cross(x - pivot()); }
  Vec3 to_body(const Vec3& world) const { return orientation.conjugate() * (world - position); }
  Vec3 to_world(const Vec3& body) const { return position + orientation * body; }
  /// Largest distance of a vertex from the pivot (m): bounds how far a point moves when the tool turns.
  double reach_from_pivot() const;

  /// The highest surface speed its remaining stages ask for (m/s; functions of time
  /// are read at `now`), for the time-step check.
  double top_speed(double now) const;

  /// Chooses the velocities for the step that starts at `time` (stage changes,
  /// functions of time, the servo from the last step's force).
  void update_velocity(double time);
  /// Moves the tool rigidly by one step at the chosen velocities; returns an upper
  /// bound of how far any of its points moved (m).
  double advance(double dt);

  // Forces the particles exert on the tool: at the last step, and summed since
  // the last reset for means over a recording interval. Torque is about the pivot.
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
  Vec3 force_sum = Vec3::Zero(), torque_sum = Vec3::Zero();
  std::int64_t summed_steps = 0;
  Vec3 mean_force() const { return summed_steps > 0 ? Vec3(force_sum / static_cast<double>(summed_steps)) : force; }
  Vec3 mean_torque() const {
    return summed_steps > 0 ? Vec3(torque_sum / static_cast<double>(summed_steps)) : torque;
  }
  void reset_means();
  /// Means over the steps since `mark` (the last step's force and torque when there are
  /// none, e.g. after a re-preparation reset the sums); moves the mark to now.
  ForceMeans means_since(ForceMark& mark) const;

  /// Per-triangle force, summed over steps since the last reset (only when tracked: output asks for it).
  bool track_triangle_forces = false;
  std::vector<Vec3> triangle_force_sum;
  std::int64_t triangle_steps = 0;
  std::vector<Vec3> mean_triangle_forces() const;
  void reset_triangle_forces();

  /// Pose, motion progress and force sums, for checkpoints. The stages are the
  /// scene's: plain stages are saved; a stage with functions of time is taken from
  /// the tool it is restored into, which must have one at the same place.
  void write_state(StateWriter& out) const;
  void read_state(StateReader& in);

 private:
  std::vector<ToolMotion> stages_;
  std::size_t stage_ = 0;
  double stage_start_ = 0.0;
  Vec3 velocity_ = Vec3::Zero(), angular_velocity_ = Vec3::Zero();
  mutable double reach_ = -1.0;
};

}  // namespace firn
