#include "racecar_mcl/ros/sim_params.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "racecar_mcl/ros/param_read.h"

namespace racecar_mcl {
namespace ros_glue {
namespace {

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

/// The map's route file if it exists, else "".
std::string DefaultRoute(const std::string& map_file) {
  const std::string route = sim::RouteFileFor(map_file);
  return !route.empty() && FileExists(route) ? route : "";
}

void RequireNonNegative(double v, const char* name) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("parameter ~") + name + " must be finite and >= 0");
  }
}

}  // namespace

SimulatorSettings LoadSimulatorSettings(const ros::NodeHandle& pnh) {
  return LoadSimulatorSettings(NodeHandleParams(pnh));
}

SimulatorSettings LoadSimulatorSettings(const ParamSource& pnh) {
  SimulatorSettings s;
  sim::SimulationOptions& o = s.sim;
  Read(pnh, "map_file", &s.map_file);
  if (s.map_file.empty()) throw std::invalid_argument("parameter ~map_file is required");
  s.route_file = DefaultRoute(s.map_file);
  Read(pnh, "route_file", &s.route_file);
  Read(pnh, "use_route", &s.use_route);
  if (s.use_route && s.route_file.empty()) {
    throw std::invalid_argument(
        "no route: set ~route_file, or ~use_route false to drive by "
        "/cmd_vel only");
  }
  Read(pnh, "seed", &o.seed);
  Read(pnh, "rate", &s.rate);
  RequireNonNegative(s.rate, "rate");
  Read(pnh, "publish_clock", &s.publish_clock);
  s.start_time_set = pnh.Has("start_time");
  Read(pnh, "start_time", &s.start_time);
  if (!(s.start_time > 0.0) || !std::isfinite(s.start_time)) {
    throw std::invalid_argument("parameter ~start_time must be finite and > 0");
  }
  Read(pnh, "duration", &s.duration);
  RequireNonNegative(s.duration, "duration");
  Read(pnh, "wait_for", &s.wait_for);
  s.wait_for.erase(std::remove(s.wait_for.begin(), s.wait_for.end(), ""), s.wait_for.end());

  Read(pnh, "speed", &o.speed);
  Read(pnh, "max_lateral_accel", &o.max_lateral_accel);
  Read(pnh, "cmd_timeout", &o.cmd_timeout);
  Read(pnh, "wheelbase", &o.vehicle.wheelbase);
  Read(pnh, "max_speed", &o.vehicle.max_speed);
  Read(pnh, "max_steering", &o.vehicle.max_steering);
  Read(pnh, "max_accel", &o.vehicle.max_accel);
  Read(pnh, "lookahead", &o.pursuit.lookahead);
  Read(pnh, "laser_x", &o.laser_mount.x);
  Read(pnh, "laser_y", &o.laser_mount.y);
  Read(pnh, "laser_yaw", &o.laser_mount.theta);
  Read(pnh, "step_rate", &o.step_rate);
  Read(pnh, "scan_rate", &o.scan_rate);
  Read(pnh, "odom_rate", &o.odom_rate);

  o.odometry.condition = sim::ParseOdometryCondition(ReadChoice(
      pnh, "odometry_noise", sim::ToString(o.odometry.condition), {"none", "gaussian", "drift"}));
  Read(pnh, "odom_k_t", &o.odometry.k_t);
  Read(pnh, "odom_k_r", &o.odometry.k_r);
  Read(pnh, "odom_k_rt", &o.odometry.k_rt);
  Read(pnh, "odom_scale_error", &o.odometry.scale_error);
  Read(pnh, "odom_heading_bias", &o.odometry.heading_bias);

  Read(pnh, "beams", &o.lidar.beams);
  Read(pnh, "fov", &o.lidar.fov);
  Read(pnh, "range_min", &o.lidar.range_min);
  Read(pnh, "range_max", &o.lidar.range_max);
  Read(pnh, "sigma_hit", &o.lidar.sigma_hit);
  Read(pnh, "p_dropout", &o.lidar.p_dropout);
  Read(pnh, "p_short", &o.lidar.p_short);
  Read(pnh, "p_random", &o.lidar.p_random);

  Read(pnh, "map_frame", &s.map_frame);
  Read(pnh, "odom_frame", &s.odom_frame);
  Read(pnh, "base_frame", &s.base_frame);
  Read(pnh, "laser_frame", &s.laser_frame);
  Read(pnh, "ground_truth_frame", &s.ground_truth_frame);
  Read(pnh, "publish_odom_tf", &s.publish_odom_tf);

  Read(pnh, "send_initial_pose", &s.send_initial_pose);
  Read(pnh, "initial_pose_delay", &s.initial_pose_delay);
  RequireNonNegative(s.initial_pose_delay, "initial_pose_delay");
  Read(pnh, "initial_pose_offset_x", &s.initial_pose_offset.x);
  Read(pnh, "initial_pose_offset_y", &s.initial_pose_offset.y);
  Read(pnh, "initial_pose_offset_a", &s.initial_pose_offset.theta);
  Read(pnh, "initial_cov_xx", &s.initial_cov[0]);
  Read(pnh, "initial_cov_yy", &s.initial_cov[1]);
  Read(pnh, "initial_cov_aa", &s.initial_cov[2]);
  for (int k = 0; k < 3; ++k) RequireNonNegative(s.initial_cov[k], "initial_cov_*");
  if (!s.initial_pose_offset.IsFinite()) {
    throw std::invalid_argument("parameters ~initial_pose_offset_* must be finite");
  }
  o.Validate();
  return s;
}

EvaluatorSettings LoadEvaluatorSettings(const ros::NodeHandle& pnh) {
  return LoadEvaluatorSettings(NodeHandleParams(pnh));
}

EvaluatorSettings LoadEvaluatorSettings(const ParamSource& pnh) {
  EvaluatorSettings s;
  Read(pnh, "estimate_topic", &s.estimate_topic);
  Read(pnh, "status_topic", &s.status_topic);
  Read(pnh, "ground_truth_topic", &s.ground_truth_topic);
  Read(pnh, "odom_topic", &s.odom_topic);
  Read(pnh, "error_topic", &s.error_topic);
  Read(pnh, "csv_file", &s.csv_file);
  Read(pnh, "duration", &s.duration);
  RequireNonNegative(s.duration, "duration");
  Read(pnh, "status_wait", &s.status_wait);
  RequireNonNegative(s.status_wait, "status_wait");
  return s;
}

}  // namespace ros_glue
}  // namespace racecar_mcl
