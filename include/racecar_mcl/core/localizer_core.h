// The filter wired to a map, a lidar and odometry: what the localizer nodelet runs, without ROS.
// It decides when to predict and correct, validates every input, and computes map -> odom.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "racecar_mcl/core/beam_model.h"
#include "racecar_mcl/core/motion_model.h"
#include "racecar_mcl/core/occupancy_grid.h"
#include "racecar_mcl/core/particle_filter.h"
#include "racecar_mcl/core/raycaster.h"
#include "racecar_mcl/core/scan.h"

namespace racecar_mcl {

/// Recovery from a wrong estimate (kidnapping, a bad initial pose): augmented MCL's short- and
/// long-term averages of the measurement likelihood, kept in the log domain per beam. A scan's
/// log-likelihood sums 61 or more beams, so a few tenths of a nat per beam between scans would
/// already swing Thrun's linear ratio w_fast / w_slow by e^10 or more; per-beam log averages
/// can be compared with a threshold in nats.
/// Lost when ell_fast < ell_slow - lost_drop for lost_after corrections in a row; while lost,
/// each correction replaces inject_fraction of the particles by poses drawn from the free
/// space and kept by how well their scans match the map (candidates_per_particle candidates
/// per injected particle).
struct RecoveryOptions {
  bool enabled = true;
  double alpha_slow = 0.001;         ///< in (0, 1): long-term average's rate per correction
  double alpha_fast = 0.1;           ///< in (alpha_slow, 1]: short-term average's rate
  double lost_drop = 1.0;            ///< [nats per beam] > 0
  int lost_after = 10;               ///< corrections the drop must last, in [1, 10000]
  double inject_fraction = 0.1;      ///< in (0, 1]
  int candidates_per_particle = 50;  ///< in [1, 1000]
  /// A global initialisation draws its particles at the first scan from this many uniform
  /// candidates per particle, kept by that scan's likelihood; 0: a plain uniform cloud.
  int global_candidates = 10;  ///< in [0, 1000]
  void Validate() const;
};

struct LocalizerOptions {
  ParticleFilterOptions filter;
  RecoveryOptions recovery;
  MotionModelOptions motion;
  BeamModelOptions beam;  ///< beam.max_range is also the raycasting range
  ScanOptions scan;
  /// Raycasting: method "lut" (default; falls back to "pcddt" when the table would exceed
  /// raycaster.lut_max_memory_mb), "pcddt", "cddt", "ray_marching" or "bresenham".
  std::string raycaster_method = "lut";
  RaycasterOptions raycaster;  ///< max_range is taken from beam.max_range
  /// Odometry increments longer than this [m] or turning more than max_odom_jump_angle [rad]
  /// between two scans are treated as an odometry reset (motor controller restart, teleport):
  /// not applied, counted, and odometry is re-anchored.
  double max_odom_jump = 1.0;
  double max_odom_jump_angle = 1.0;
  /// Correct only after the robot moved this far [m] or turned this much [rad] since the last
  /// correction (amcl's update_min_d / update_min_a). A parked car otherwise folds the same
  /// view into the weights again and again and collapses its particle cloud. 0 corrects on
  /// every scan. The estimate and map -> odom are still refreshed for every scan.
  double update_min_distance = 0.01;
  double update_min_angle = 0.01;
  /// Initial poses farther than this [m] from the map's bounding box are rejected.
  double max_initial_pose_distance = 1000.0;
  /// Throws std::invalid_argument naming the bad option (also those of the parts).
  void Validate() const;
};

/// A map with the raycaster built for it: built off the update path, swapped in whole.
struct MapBundle {
  std::shared_ptr<const OccupancyGrid> grid;
  std::unique_ptr<Raycaster> caster;
  std::string note;  ///< e.g. why lut fell back to pcddt
};

/// Builds the raycaster for a grid (may take seconds: call it away from the update thread).
/// Throws std::invalid_argument for a bad method or options.
std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const LocalizerOptions& options,
                                                ThreadPool* pool = nullptr);

/// Counters of everything the localizer refused or skipped (shown on diagnostics).
struct LocalizerCounters {
  uint64_t updates = 0;
  uint64_t scans_rejected = 0;  ///< bad header, too few usable beams
  uint64_t scans_without_map = 0;
  uint64_t scans_without_initial_pose = 0;
  uint64_t stamps_out_of_order = 0;  ///< older than or equal to the last processed scan
  uint64_t odometry_jumps = 0;
  uint64_t odometry_rejected = 0;     ///< non-finite odometry poses, or beyond 1e9 m
  uint64_t corrections_rejected = 0;  ///< no particle had a finite likelihood
  uint64_t stationary_skips = 0;      ///< scans not folded in: robot not moved enough
  uint64_t initial_poses_rejected = 0;
  uint64_t beams_dropped = 0;  ///< NaN, -inf, 0, below range_min (summed over scans)
  uint64_t lost_events = 0;    ///< transitions into the lost state
  uint64_t injected_particles = 0;
};

/// What one scan did.
struct UpdateResult {
  enum class Status {
    kUpdated,             ///< predicted, corrected, maybe resampled; estimate is fresh
    kNoMap,               ///< nothing done
    kNoInitialPose,       ///< nothing done
    kScanRejected,        ///< nothing done; `message` says why
    kStampOutOfOrder,     ///< nothing done (duplicate or older stamp)
    kBadOdometry,         ///< nothing done (odometry pose non-finite or beyond 1e9 m)
    kCorrectionRejected,  ///< predicted only; weights kept
    kStationary,          ///< predicted only: not moved enough since the last correction
  };
  Status status = Status::kNoMap;
  std::string message;
  bool odometry_jump = false;  ///< the increment was too large and was not applied
  bool resampled = false;
  /// Effective sample size of the corrected weights before resampling, in [1, particles]
  /// (kUpdated only, else NaN): how well the cloud explains the scan.
  double ess = std::numeric_limits<double>::quiet_NaN();
  /// The scan's log-likelihood per beam under the predicted cloud and its short- and long-term
  /// averages [nats] (kUpdated only, else NaN); see RecoveryOptions.
  double log_likelihood = std::numeric_limits<double>::quiet_NaN();
  double log_likelihood_fast = std::numeric_limits<double>::quiet_NaN();
  double log_likelihood_slow = std::numeric_limits<double>::quiet_NaN();
  bool lost = false;  ///< after this update
  int injected = 0;   ///< particles replaced by recovery in this update
};

/// Not thread-safe by itself: the ROS layer serialises calls (see ros/localizer.h).
class LocalizerCore {
 public:
  /// Throws std::invalid_argument for invalid options.
  explicit LocalizerCore(const LocalizerOptions& options);

  const LocalizerOptions& options() const { return options_; }
  /// Replaces options between updates. A new particle count or seed re-initialises the
  /// particles around the current estimate (with its covariance). Returns true when the
  /// raycaster depends on what changed (method, theta bins, unknown policy, range, LUT cap):
  /// the caller must then build and SetMap a new MapBundle. Throws std::invalid_argument (and
  /// keeps the old options) when invalid.
  bool SetOptions(const LocalizerOptions& options);

  /// New options validated, with the models they need already built (tables and all), so a
  /// reconfiguration can be prepared away from the update thread and swapped in quickly.
  struct PreparedOptions {
    LocalizerOptions options;
    std::shared_ptr<const MotionModel> motion;
    std::shared_ptr<const BeamModel> beam;
  };
  /// Throws std::invalid_argument for invalid options.
  static std::shared_ptr<const PreparedOptions> Prepare(const LocalizerOptions& options);
  /// Swaps prepared options in (see SetOptions for what it re-initialises and returns).
  bool Apply(const PreparedOptions& prepared);

  /// Swaps in a new map (whole, atomically with respect to updates). Particles are kept; a
  /// pending initial pose is applied now.
  void SetMap(std::shared_ptr<const MapBundle> map);
  const MapBundle* map() const { return map_.get(); }

  /// Sets the pose (base_link in the map frame [m, rad]) with its covariance (x, y, yaw). Returns
  /// false with `why` for non-finite values, negative variances, variances above 1e12 m^2 (x, y)
  /// or 1e4 rad^2 (yaw), a non-PSD covariance or a pose far outside the map; the filter is
  /// untouched then. Without a map yet, it is remembered and applied when the map arrives.
  bool SetInitialPose(const Pose2& pose, const Eigen::Matrix3d& covariance, std::string* why);
  /// Spreads particles uniformly over the free space of the map (false without a map).
  bool SetGlobal();
  bool initialized() const { return initialized_; }
  /// In the lost state (see RecoveryOptions), as of the last correction.
  bool lost() const { return lost_; }

  /// One scan: `scan` as received, `mount` the laser in base_link at the scan time (from tf),
  /// `upside_down` when the laser's z axis points down in base_link (beam angles then turn the
  /// other way), `odom_pose` base_link in the odom frame at the scan time, `stamp` [s] the scan's
  /// time. Predicts with the odometry increment since the previous scan, corrects, resamples
  /// when the ESS is low.
  UpdateResult ProcessScan(const ScanView& scan, const SensorOffset& mount, bool upside_down,
                           const Pose2& odom_pose, double stamp);

  /// The current estimate (base_link in map) and the map -> odom transform at the last update.
  const PoseEstimate& estimate() const { return estimate_; }
  const Pose2& map_to_odom() const { return map_to_odom_; }
  double last_stamp() const { return last_stamp_; }
  /// Forgets the last scan stamp and odometry anchor (time jumped backwards: bag loop, sim
  /// reset). Particles are kept.
  void ResetTime();

  /// How well the estimate explains the last corrected scan: the fraction, in [0, 1], of its
  /// kept beams (max-range readings excluded) whose range is within `tolerance` [m] of the
  /// map's prediction from the estimate. A check of (global) localization without ground
  /// truth. NaN before the first correction or when no beam qualifies.
  double ScanAgreement(float tolerance) const;

  const ParticleFilter& filter() const { return *filter_; }
  const PreparedScan& last_scan() const { return prepared_; }
  const LocalizerCounters& counters() const { return counters_; }

 private:
  void ApplyInitialPose(const Pose2& pose, const Eigen::Matrix3d& cov);

  LocalizerOptions options_;
  std::unique_ptr<ParticleFilter> filter_;
  std::shared_ptr<const MotionModel> motion_;
  std::shared_ptr<const BeamModel> beam_;
  std::shared_ptr<const MapBundle> map_;
  PreparedScan prepared_;
  BeamSet beams_;
  std::vector<int32_t> rows_;
  ParticleFilter::MeasurementModel measurement_;
  // Per-scan state read by measurement_ (set before each Correct()).
  SensorOffset mount_;
  std::vector<float> corrected_ranges_;       // the last corrected scan's kept ranges
  mutable Eigen::MatrixXf agreement_ranges_;  // ScanAgreement's scratch
  void ResetLikelihoodAverages();
  int Recover(Rng& rng, double fraction);  // returns the number of particles injected
  // [s] of scan time after a global initialisation with kGlobalPhaseFraction injected per
  // correction. In scan time, not corrections: a 5 Hz log must not get eight times as long.
  static constexpr double kGlobalPhase = 10.0;
  static constexpr double kGlobalPhaseFraction = 0.05;
  bool global_phase_ = false;  // set by SetGlobal, over kGlobalPhase after global_start_
  double global_start_ = 0.0;  // [s] stamp of the first correction after SetGlobal (NaN: none yet)
  /// k poses from the free space kept by the current scan's likelihood among
  /// k * candidates_per_pose uniform candidates, into picked_. False without free space or
  /// when no candidate explains the scan.
  bool SampleFromScan(int64_t k, int candidates_per_pose, Rng& rng);
  bool global_proposal_pending_ = false;
  std::vector<int64_t> free_cells_;  // of map_, for recovery candidates
  bool has_averages_ = false;
  double ell_fast_ = 0.0, ell_slow_ = 0.0;
  bool lost_ = false;
  int below_ = 0;  // corrections in a row below the lost threshold
  uint64_t recoveries_ = 0;
  Eigen::Matrix3Xf candidates_, picked_;  // recovery scratch (allocated when first lost)
  Eigen::VectorXd candidate_loglik_, candidate_weights_, candidate_cumulative_;
  Eigen::VectorXi candidate_indices_;
  bool initialized_ = false;
  bool has_pending_pose_ = false;
  Pose2 pending_pose_;
  Eigen::Matrix3d pending_cov_ = Eigen::Matrix3d::Zero();
  bool has_odom_anchor_ = false;
  bool corrected_since_init_ = false;
  double moved_since_correction_ = 0.0;   ///< [m]
  double turned_since_correction_ = 0.0;  ///< [rad]
  Pose2 last_odom_;
  double last_stamp_ = -1e300;
  PoseEstimate estimate_;
  Pose2 map_to_odom_;
  LocalizerCounters counters_;
};

}  // namespace racecar_mcl
