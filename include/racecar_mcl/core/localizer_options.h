// The localizer's options: one struct per component, gathered for LocalizerCore. Their names,
// defaults, ranges and units as parameters are in docs/parameters.md.
#pragma once

#include <string>
#include <vector>

#include "racecar_mcl/core/map_bundle.h"
#include "racecar_mcl/core/motion_model.h"
#include "racecar_mcl/core/odometry_path.h"
#include "racecar_mcl/core/particle_filter.h"
#include "racecar_mcl/core/recovery.h"
#include "racecar_mcl/core/scan.h"
#include "racecar_mcl/core/sensor_model.h"
#include "racecar_mcl/core/update_policy.h"

namespace racecar_mcl::core {

struct LocalizerOptions {
  ParticleFilterOptions filter;
  RecoveryOptions recovery;
  MotionModelOptions motion;
  SensorModelOptions sensor;
  ScanOptions scan;  ///< scan.max_range is also the sensor model's and the raycaster's range
  MapBundleOptions map;
  UpdatePolicyOptions policy;
  /// An odometry step longer than max_odom_jump + max_odom_speed * dt [m] or turning more
  /// than max_odom_jump_angle + max_odom_turn_rate * dt [rad], dt [s] the time it spans, is an
  /// odometry reset (motor controller restart, teleport): not applied, counted, and odometry
  /// is re-anchored. A step is the increment between two odometry readings when the scan
  /// brings them (ScanInput::odom_path), else the increment since the last scan.
  double max_odom_jump = 1.0;
  double max_odom_jump_angle = 1.0;
  double max_odom_speed = 0.0;      ///< [m/s] 0: the limit does not grow with dt
  double max_odom_turn_rate = 0.0;  ///< [rad/s]
  /// The limits above as one object.
  OdometryJumpLimits jump_limits() const {
    return {max_odom_jump, max_odom_jump_angle, max_odom_speed, max_odom_turn_rate};
  }
  /// Initial poses farther than this [m] from the map's bounding box are rejected.
  double max_initial_pose_distance = 1000.0;
  /// Throws std::invalid_argument naming the bad option (also those of the parts).
  void Validate() const;
};

/// Every parameter of the localizer's core: the component tables and its own.
const ParamTable<LocalizerOptions>& LocalizerParams();

/// What amcl's parameter files mean that the names alone do not say, applied after the tables
/// read `source` into `options` (`aliases_used` as ParamTable::Load reports them); a note per
/// change goes to `notes`:
///  - amcl's mixture weights need not sum to 1: read under amcl's names (laser_z_*), the four
///    are scaled to sum 1 (every model is invariant to that scale but amcl_compat's);
///  - amcl's beam model has only the exponential short part: with the laser model read under
///    amcl's names (laser_*), short_model exponential unless given;
///  - amcl has no `particles`: in a file read under amcl's names (`aliases_used` not empty)
///    without `particles`, a count outside [min_particles, max_particles] is clamped into that
///    range (elsewhere it is refused, as before).
void ApplyAmclConventions(const ParamSource& source, const std::vector<std::string>& aliases_used,
                          LocalizerOptions* options, std::vector<std::string>* notes);

/// Reads every localizer-core parameter `params` holds into `options` (names the core does not
/// know, such as the ROS settings' frames, are left to the caller), applies
/// ApplyAmclConventions, then validates. Throws std::invalid_argument naming the parameter.
void LoadLocalizerOptions(const ParamSource& params, LocalizerOptions* options);

/// The yaml layers an offline tool reads: `file` (empty: the defaults) under `command_line`
/// (yaml text built from its flags) under `overrides` (the user's --set). Throws like
/// LoadLocalizerOptions, and std::runtime_error for yaml that cannot be read.
void LoadLocalizerOptions(const std::string& file, const std::string& command_line,
                          const std::string& overrides, LocalizerOptions* options);
/// The same with a second file over the first (`file_overrides`, empty: none), as the launch
/// files' `localizer_overrides` is over `localizer_params`, under the command line and --set.
void LoadLocalizerOptions(const std::string& file, const std::string& file_overrides,
                          const std::string& command_line, const std::string& overrides,
                          LocalizerOptions* options);

/// BuildMapBundle with the localizer's options for the map, the sensor model and the range.
std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const LocalizerOptions& options,
                                                ThreadPool* pool = nullptr);

}  // namespace racecar_mcl::core
