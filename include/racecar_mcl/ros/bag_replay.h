// Offline replay of a recorded bag through the localizer's core, with the node's parameter
// files, as fast as the CPU allows (no ROS master): what mcl_replay runs.
//
// Pass 1 reads odometry (nav_msgs/Odometry on odom_topic, or tf odom -> base_link), the tf tree
// (/tf, /tf_static) and the reference poses; pass 2 feeds every scan, in bag order, with the
// odometry at its stamp (PoseBuffer, the node's rules) and the laser mount from tf, to
// LocalizerCore. Scans the core refuses (stamps not increasing, bad scans, no odometry) are
// counted, never guessed around.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "racecar_mcl/core/localizer_core.h"
#include "racecar_mcl/core/pose2.h"
#include "racecar_mcl/ros/params.h"
#include "racecar_mcl/sim/metrics.h"

namespace racecar_mcl {
namespace ros_glue {

struct ReplayOptions {
  std::string bag;
  std::string scan_topic = "/scan";
  std::string odom_topic = "/odom";  ///< with odom_source "topic"
  /// A topic in the bag (geometry_msgs/PoseStamped, PoseWithCovarianceStamped or
  /// nav_msgs/Odometry: base_link in the map frame) or a TUM file (a relative path, or an
  /// absolute one that names an existing file); empty: no reference.
  std::string reference;
  /// The start: an explicit pose, else `global`, else the reference at the first scan.
  std::optional<Pose2> initial_pose;
  bool global = false;
  /// Laser in base_link [m, rad] when the bag has no tf for it.
  std::optional<Pose2> laser_pose;
  double reference_max_gap = 1.0;    ///< [s] reference poses are not interpolated across more
  float agreement_tolerance = 0.3f;  ///< [m] see ReplayRow::agreement
};

/// One processed scan.
struct ReplayRow {
  double stamp = 0.0;  ///< [s] the scan's
  Pose2 estimate;      ///< base_link in map
  Pose2 odom;          ///< base_link in odom
  bool has_reference = false;
  Pose2 reference;  ///< base_link in map, when has_reference
  double ess = 0.0;
  int particles = 0;
  double update_ms = 0.0;  ///< wall time of LocalizerCore::ProcessScan
  /// LocalizerCore::ScanAgreement(agreement_tolerance) after this scan (NaN before the first
  /// correction).
  double agreement = 0.0;
};

struct ReplayCounters {
  long scans = 0;        ///< on scan_topic
  long processed = 0;    ///< rows (estimate published)
  long corrections = 0;  ///< of which with a sensor correction
  long stamps_out_of_order = 0;
  long scans_rejected = 0;  ///< bad scans (core's reasons)
  long no_odometry = 0;
  long no_laser_transform = 0;
  long before_reference = 0;  ///< skipped until the reference (the start) begins
  long odom_messages = 0;
  long odom_rejected = 0;  ///< non-finite, or not after the previous one
  long reference_poses = 0;
  long reference_missing = 0;  ///< rows without a reference at their stamp
  double wall_s = 0.0;         ///< pass 2 wall time
};

class BagReplay {
 public:
  /// Loads the map and builds the core. Throws std::invalid_argument / std::runtime_error with
  /// a message naming the problem (bad parameters, unreadable map).
  BagReplay(const LocalizerOptions& core, const RosSettings& ros, const ReplayOptions& options);

  /// Runs both passes. `progress(done, total)` is called now and then (total = scans in the
  /// bag). Throws std::runtime_error for an unreadable bag, a bag without scans on scan_topic
  /// (naming the topics it has), no odometry at all, or no way to start (no initial pose, no
  /// reference, not global).
  void Run(const std::function<void(long, long)>& progress = nullptr);

  const std::vector<ReplayRow>& rows() const { return rows_; }
  const ReplayCounters& counters() const { return counters_; }
  /// Error samples for sim::ComputeMetrics (t since the first row).
  std::vector<sim::ErrorSample> ErrorSamples() const;
  const LocalizerCore& core() const { return *core_; }

 private:
  LocalizerOptions core_options_;
  RosSettings ros_;
  ReplayOptions options_;
  std::unique_ptr<LocalizerCore> core_;
  std::vector<ReplayRow> rows_;
  ReplayCounters counters_;
};

/// Reads a TUM trajectory (`t x y z qx qy qz qw` per line, '#' comments) as planar poses.
/// Throws std::runtime_error naming the file and line.
std::vector<std::pair<double, Pose2>> ReadTum(const std::string& path);

}  // namespace ros_glue
}  // namespace racecar_mcl
