// Every ROS parameter of the localizer, read in this one place into the core's options structs.
#pragma once

#include <ros/node_handle.h>

#include <string>

#include "racecar_mcl/MCLConfig.h"
#include "racecar_mcl/core/localizer_core.h"
#include "racecar_mcl/ros/param_read.h"

namespace racecar_mcl {
namespace ros_glue {

/// ROS-side settings (frames, topics, modes) that the core does not know about.
struct RosSettings {
  std::string map_frame = "map";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  /// "map_to_odom" (REP 105, default) or "map_to_base" (no odom frame, e.g. the MIT simulator).
  std::string tf_mode = "map_to_odom";
  bool publish_tf = true;
  double transform_tolerance = 0.1;  ///< [s] added to the scan stamp of map -> odom
  /// "tf" (odom -> base_link from tf, default) or "topic" (nav_msgs/Odometry on `odom`).
  std::string odom_source = "tf";
  /// "file" (map_file, loaded by the node) or "topic" (latched nav_msgs/OccupancyGrid on `map`).
  std::string map_source = "file";
  std::string map_file;
  int max_viz_particles = 500;
  double tf_timeout = 0.05;  ///< [s] how long a scan waits for its transforms
  /// Initial pose from parameters (initial_pose_x/y/a, initial_cov_xx/yy/aa), applied at start.
  bool use_initial_pose = false;
  /// Without an initial pose, localize globally as soon as the map is in (amcl has no such
  /// switch; the MIT filter waits for a click).
  bool global_localization_at_start = false;
  double initial_pose[3] = {0.0, 0.0, 0.0};
  double initial_cov[3] = {0.25, 0.25, 0.07};  ///< variances [m^2, m^2, rad^2] (amcl's defaults)
  double diagnostics_period = 1.0;             ///< [s]
};

/// Reads all parameters from `pnh` (the private node handle) over the defaults in `core` and
/// `ros`. Parameter names (all private, `~name`):
///   frames and modes: map_frame, odom_frame, base_frame, tf_mode, publish_tf,
///     transform_tolerance, odom_source, map_source, map_file, max_viz_particles, tf_timeout,
///     use_initial_pose, global_localization_at_start, initial_pose_x, initial_pose_y,
///     initial_pose_a, initial_cov_xx,
///     initial_cov_yy, initial_cov_aa, diagnostics_period
///   filter: particles, min_particles, max_particles, kld_err, kld_z (KLD sampling),
///   resample_threshold,
///     resampling (systematic | multinomial), seed, threads
///   motion: motion_model (odometry | gaussian_fixed), alpha1..alpha4, sigma_x, sigma_y,
///     sigma_theta, noise_when_stationary
///   sensor: z_hit, z_short, z_max, z_rand, sigma_hit, short_model (linear | exponential),
///     lambda_short, max_range, table_size, squash, max_beams
///   raycasting: raycaster (lut | pcddt | cddt | ray_marching | bresenham), theta_bins,
///     unknown_is_occupied, lut_max_memory_mb
///   robustness: max_odom_jump, max_odom_jump_angle, max_initial_pose_distance,
///     update_min_d, update_min_a (amcl's names)
///   recovery: recovery (bool), recovery_alpha_slow, recovery_alpha_fast, recovery_lost_drop,
///     recovery_inject_fraction, recovery_candidates (core RecoveryOptions)
/// Throws std::invalid_argument naming the parameter for a wrong type or an unknown enum value
/// (range checks are the options' own Validate()).
void LoadParameters(const ros::NodeHandle& pnh, LocalizerOptions* core, RosSettings* ros);
/// The same from any source: mcl_replay reads the cfg/*.yaml files with YamlParams.
void LoadParameters(const ParamSource& params, LocalizerOptions* core, RosSettings* ros);

/// What the offline tools (mcl_replay, global_bench) load: the rosparam yaml `file` (empty:
/// the defaults), under `command_line` (yaml text a tool builds from its flags), under
/// `overrides` (the user's --set yaml mapping). Throws like LoadParameters, and
/// std::runtime_error for yaml that cannot be read.
void LoadToolParameters(const std::string& file, const std::string& command_line,
                        const std::string& overrides, LocalizerOptions* core, RosSettings* ros);

/// The dynamic_reconfigure values (cfg/MCL.cfg) over `core`. The four mixture weights are
/// normalised to sum 1 (a slider cannot keep them summing to 1). Throws std::invalid_argument
/// when the result is invalid.
void ApplyConfig(const MCLConfig& config, LocalizerOptions* core);

/// The current options as a dynamic_reconfigure config (to initialise the server).
MCLConfig ToConfig(const LocalizerOptions& core);

}  // namespace ros_glue
}  // namespace racecar_mcl
