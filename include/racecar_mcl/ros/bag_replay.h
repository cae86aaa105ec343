// Offline replay of a recorded bag through the localizer's core, with the node's parameter
// files, as fast as the CPU allows (no ROS master): what mcl_replay runs.
//
// The constructor checks the bag before the expensive work (the map, the raycaster): pass 1
// reads odometry (nav_msgs/Odometry on odom_topic, or tf odom -> base_link) through the node's
// OdometryInput, the tf tree (/tf, /tf_static) and the reference poses, and the scans' headers
// are checked against them. Run's pass 2 feeds every scan, in bag order, through the node's
// ScanPath (scan_input.h: the time rule, the laser mount from tf, the odometry at the stamp)
// to LocalizerCore. Scans the core refuses (stamps not increasing, bad scans, no odometry) are
// counted, never guessed around; a replay that processed (or, by the check, could process) too
// few of its scans is refused (ReplayRefused).
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "racecar_mcl/core/localizer_core.h"
#include "racecar_mcl/core/map_bundle_build.h"
#include "racecar_mcl/core/pose2.h"
#include "racecar_mcl/ros/params.h"
#include "racecar_mcl/sim/metrics.h"

namespace rosbag {
class Bag;
}

namespace racecar_mcl::ros_bridge {

struct ReplayOptions {
  std::string bag;
  std::string scan_topic = "/scan";
  std::string odom_topic = "/odom";  ///< with odom_source "topic"
  /// A topic in the bag (geometry_msgs/PoseStamped, PoseWithCovarianceStamped or
  /// nav_msgs/Odometry: base_link in the map frame) or a TUM file (a relative path, or an
  /// absolute one that names an existing file); empty: no reference.
  std::string reference;
  /// The start: an explicit pose, else `global`, else the reference at the first scan.
  std::optional<core::Pose2> initial_pose;
  bool global = false;
  /// Laser in base_link [m, rad] when the bag has no tf for it.
  std::optional<core::Pose2> laser_pose;
  double reference_max_gap = 1.0;    ///< [s] reference poses are not interpolated across more
  float agreement_tolerance = 0.3f;  ///< [m] see ReplayRow::agreement
  /// [0, 1] the replay is refused when fewer than this fraction of the scans on scan_topic
  /// are processed (ReplayCounters::processed), or none is.
  double min_processed = 0.95;
  /// Give the core the odometry messages between two scans (ScanInput::odom_path); false:
  /// only the odometry at each scan's stamp, as without an odometry topic.
  bool odom_path = true;
  /// Serve with the interim raycaster (MapBundleOptions::interim_raycaster) while a slow one is
  /// built on a thread beside the replay, swapped in between two scans when ready, as the node
  /// starts. The run then depends on how fast the build is (not reproducible); false (the
  /// default): wait for the full build before the first scan.
  bool interim = false;
};

/// The raycaster's build and, with ReplayOptions::interim, which one served when (summaries).
struct ReplaySwap {
  std::string interim;  ///< the interim method; empty when none served
  double interim_build_s = 0.0;
  /// [s] the full raycaster's build (and sensor model); NaN when the replay ended before it was
  /// ready.
  double full_build_s = std::numeric_limits<double>::quiet_NaN();
  long scans_on_interim = 0;  ///< scans fed before the full raycaster was swapped in
};

/// One processed scan.
struct ReplayRow {
  double stamp = 0.0;    ///< [s] the scan's
  core::Pose2 estimate;  ///< base_link in map
  core::Pose2 odom;      ///< base_link in odom
  bool has_reference = false;
  core::Pose2 reference;  ///< base_link in map, when has_reference
  double ess = 0.0;
  int particles = 0;
  double update_ms = 0.0;  ///< wall time of LocalizerCore::ProcessScan
  /// LocalizerCore::ScanAgreement(agreement_tolerance) after this scan (NaN before the first
  /// correction).
  double agreement = 0.0;
  core::UpdateResult update;  ///< what ProcessScan reported
};

struct ReplayCounters {
  long scans = 0;  ///< on scan_topic
  /// Rows: scans the filter ran on (its motion update, with or without a sensor correction)
  /// and that gave an estimate. In BagReplay::check(): at most this many can be.
  long processed = 0;
  long corrections = 0;  ///< of which with a sensor correction
  long stamps_out_of_order = 0;
  long scans_rejected = 0;  ///< bad scans (core's reasons)
  long no_odometry = 0;
  long no_laser_transform = 0;
  long before_reference = 0;  ///< skipped until the reference (the start) begins
  long zero_stamps = 0;       ///< scans stamped 0 (also counted under one of the reasons)
  /// Scans more than kTimeJumpBack older than the previous one: the core's time was reset
  /// there (a bag of a looped or restarted recording).
  long time_jumps = 0;
  long odom_messages = 0;  ///< read on odom_topic (or tf odom -> base_link)
  /// Not valid poses (OdometryInput's rules), or repeated or up to kTimeJumpBack older stamps.
  long odom_rejected = 0;
  /// Odometry more than kTimeJumpBack older than the newest: a new epoch of odometry began
  /// there; the scans after k jumps back of their own use the k-th (OdometryInput::kNewEpoch).
  long odom_time_jumps = 0;
  long reference_poses = 0;
  long reference_missing = 0;  ///< rows without a reference at their stamp
  double wall_s = 0.0;         ///< pass 2 wall time
};

/// "Fewer than ReplayOptions::min_processed of the scans were (or could be) processed": the
/// replay has no figure to report. what() names the counts and the reasons.
class ReplayRefused : public std::runtime_error {
 public:
  ReplayRefused(const std::string& what, const ReplayCounters& counters, bool before_map)
      : std::runtime_error(what), counters_(counters), before_map_(before_map) {}
  /// The run's counters, or the check's (processed = at most that many) when before_map().
  const ReplayCounters& counters() const { return counters_; }
  /// Refused by the check in the constructor: no map loaded, no raycaster built.
  bool before_map() const { return before_map_; }

 private:
  ReplayCounters counters_;
  bool before_map_;
};

/// The bag's data from pass 1 (odometry, reference, tf), kept for pass 2.
struct BagData;

class BagReplay {
 public:
  /// Validates the options, reads pass 1 and checks the scans' headers, then loads the map and
  /// builds the core. Throws ReplayRefused, before loading the map, when the check shows that
  /// fewer than options.min_processed of the scans can be processed: no odometry at all, or
  /// at the scans' stamps; stamps that do not increase (every stamp 0, say): at most the
  /// longest strictly increasing run of stamps among the usable scans can be. Throws
  /// std::invalid_argument / std::runtime_error with a message naming the problem (bad
  /// parameters, an unreadable bag or map, no scans on scan_topic (naming the topics the bag
  /// has), scans of another type, a reference topic without poses, no way to start: no initial
  /// pose, no reference, not global); a fault of rosbag or tf2 on the bag's data comes out as a
  /// std::runtime_error naming the bag and what was being read.
  BagReplay(const core::LocalizerOptions& core, const RosSettings& ros,
            const ReplayOptions& options);
  ~BagReplay();

  /// Runs pass 2. `progress(done, total)` is called now and then (total = scans in the bag).
  /// Throws ReplayRefused when fewer than options.min_processed of the scans were processed,
  /// std::runtime_error for an unreadable bag or a start pose the core refuses.
  void Run(const std::function<void(long, long)>& progress = nullptr);

  const std::vector<ReplayRow>& rows() const { return rows_; }
  const ReplayCounters& counters() const { return counters_; }
  /// Error samples for sim::ComputeMetrics (t since the first row).
  std::vector<sim::ErrorSample> ErrorSamples() const;
  const core::LocalizerCore& core() const { return *core_; }
  /// What the constructor's check found (processed: at most that many can be).
  const ReplayCounters& check() const { return check_; }
  const ReplaySwap& swap() const { return swap_; }

 private:
  /// The bag's topics the replay reads.
  std::vector<std::string> Topics() const;
  /// Pass 1 and the check of the scans' headers (fills data_ and check_).
  void ReadAndCheck(rosbag::Bag& bag);
  /// With options_.interim: swaps in a bundle the build finished, between two scans.
  void TakeFinishedMap();
  /// Pass 2 (fills rows_ and counters_).
  void Feed(rosbag::Bag& bag, const std::function<void(long, long)>& progress);
  core::LocalizerOptions core_options_;
  RosSettings ros_;
  ReplayOptions options_;
  std::unique_ptr<core::LocalizerCore> core_;
  std::unique_ptr<BagData> data_;
  std::vector<ReplayRow> rows_;
  ReplayCounters counters_, check_;
  std::unique_ptr<core::BackgroundMapBuild> build_;  ///< with options_.interim, until done
  ReplaySwap swap_;
};

/// "2 stamps out of order, 0 rejected, ..." for every reason in `counters` a scan is dropped
/// for, in pass 2's order, and the scans stamped 0 when there are any.
std::string DescribeDropped(const ReplayCounters& counters);

/// Reads a TUM trajectory (`t x y z qx qy qz qw` per line, '#' comments) as planar poses.
/// Throws std::runtime_error naming the file and line.
std::vector<std::pair<double, core::Pose2>> ReadTum(const std::string& path);

}  // namespace racecar_mcl::ros_bridge
