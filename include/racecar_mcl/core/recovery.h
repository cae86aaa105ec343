// Recovery from a wrong estimate (kidnapping, a bad initial pose, a global start): augmented
// MCL's likelihood monitor, the policy that decides how many particles to replace, and the
// scan-matched sampler that draws the replacements from the free space.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "racecar_mcl/core/distance_field.h"
#include "racecar_mcl/core/occupancy_grid.h"
#include "racecar_mcl/core/param_table.h"
#include "racecar_mcl/core/random.h"
#include "racecar_mcl/core/sensor_model.h"
#include "racecar_mcl/core/thread_pool.h"

namespace racecar_mcl::core {

/// Augmented MCL's short- and long-term averages of the measurement likelihood, kept in the log
/// domain per beam. A scan's log-likelihood sums 61 or more beams, so a few tenths of a nat per
/// beam between scans would already swing Thrun's linear ratio w_fast / w_slow by e^10 or more;
/// per-beam log averages can be compared with a threshold in nats.
/// Lost when ell_fast < ell_slow - lost_drop for lost_after corrections in a row; while lost,
/// each correction replaces inject_fraction of the particles by poses drawn from the free
/// space and kept by how well their scans match the map (candidates_per_particle candidates
/// per injected particle).
struct RecoveryOptions {
  bool enabled = true;
  /// The averages' rates per correction. 0 for either switches recovery off, as in amcl (whose
  /// example files set both to 0): the averages then never move, no injection.
  double alpha_slow = 0.001;  ///< in [0, 1): long-term average's rate
  double alpha_fast = 0.1;    ///< in (alpha_slow, 1], or 0: short-term average's rate
  /// Injects: enabled and both rates > 0.
  bool active() const { return enabled && alpha_slow > 0.0 && alpha_fast > 0.0; }
  double lost_drop = 1.0;            ///< [nats per beam] > 0
  int lost_after = 10;               ///< corrections the drop must last, in [1, 10000]
  double inject_fraction = 0.1;      ///< in (0, 1]
  int candidates_per_particle = 50;  ///< in [1, 1000]
  /// [nats] >= 0: an injected particle starts with this much less log-weight than the
  /// resampled ones, so a place that explains the scan it was drawn for takes over only when it
  /// explains the next scans this much better (in the filter's tempered log-likelihood) than the
  /// cloud does. 0: the same weight.
  double inject_penalty = 0.0;
  /// A global initialisation draws its particles at the first scan from this many uniform
  /// candidates per particle, kept by that scan's likelihood; 0: a plain uniform cloud.
  int global_candidates = 10;  ///< in [0, 1000]
  /// (0, 1]: a global start's candidates are first scored by how far their beam end points fall
  /// from obstacles in a coarse distance field (cells of about 0.2 m: ~10 ns per beam where the
  /// raycaster may take 0.3 us), and only this fraction of them, the best, by the sensor model;
  /// 1: every candidate is scored by the sensor model (the cheaper pass is skipped).
  double global_prefilter = 1.0;
  /// [s] of scan time after a global initialisation during which global_inject_fraction of the
  /// cloud is redrawn from scan-matched poses at every correction, keeping the right place
  /// alive while a wrong one explains the first scans as well. In scan time, not corrections:
  /// a 5 Hz log must not get eight times as long. 0: no injection after a global start.
  double global_inject_duration = 10.0;  ///< [s] >= 0
  double global_inject_fraction = 0.05;  ///< in (0, 1]
  /// Before any particle is injected: a correction whose scan log-likelihood per beam falls
  /// more than inflate_drop below the long-term average is tried again from the cloud before
  /// its motion update, with the motion noise widened by N(0, inflate_sigma_xy) in x and y and
  /// N(0, inflate_sigma_theta) in heading (particle frame); the retry is kept when the cloud
  /// explains the scan better (a higher log p(scan | cloud)). Unmodelled motion (a turn the
  /// odometry missed, a long gap between scans) is then found near the cloud, not by
  /// injection. 0: off.
  double inflate_drop = 0.0;         ///< [nats per beam] >= 0
  double inflate_sigma_xy = 0.3;     ///< [m] >= 0
  double inflate_sigma_theta = 0.5;  ///< [rad] >= 0
  /// Throws std::invalid_argument naming the bad option.
  void Validate() const;
};

/// The parameters of RecoveryOptions (docs/parameters.md).
const ParamTable<RecoveryOptions>& RecoveryParams();

/// What one correction told the recovery policy.
struct RecoveryDecision {
  double fast = 0.0, slow = 0.0;  ///< the averages after it [nats per beam]
  bool lost = false;              ///< in the lost state after it
  bool became_lost = false;       ///< it made the filter lost
  /// Share of the particles to replace by scan-matched poses now (0: resample as usual).
  double inject_fraction = 0.0;
};

/// The likelihood monitor and the injection schedule: while lost, and for
/// global_inject_duration seconds of scan time after a global start (where a wrong place can
/// explain the first scans as well as the right one), part of the cloud is redrawn from
/// scan-matched poses.
class RecoveryPolicy {
 public:
  explicit RecoveryPolicy(const RecoveryOptions& options) : options_(options) {}
  void SetOptions(const RecoveryOptions& options) { options_ = options; }
  const RecoveryOptions& options() const { return options_; }
  /// A new initial pose: forget the averages, leave the lost state and any global phase.
  void Reset();
  /// A global start: Reset, then the global phase begins at the next correction.
  void StartGlobal();
  /// Folds in a correction at `stamp` [s] whose scan log-likelihood was `nats_per_beam`.
  RecoveryDecision AfterCorrection(double nats_per_beam, double stamp);
  bool lost() const { return lost_; }
  /// Whether a correction with this log-likelihood per beam should be retried with more
  /// motion noise (RecoveryOptions::inflate_drop; never before the first correction).
  bool ShouldRetry(double nats_per_beam) const {
    return options_.inflate_drop > 0.0 && has_averages_ &&
           nats_per_beam < slow_ - options_.inflate_drop;
  }
  /// Whether retries are possible at all (on, and the averages are known).
  bool MayRetry() const { return options_.inflate_drop > 0.0 && has_averages_; }

 private:
  RecoveryOptions options_;
  bool has_averages_ = false;
  double fast_ = 0.0, slow_ = 0.0;
  bool lost_ = false;
  int below_ = 0;  // corrections in a row below the lost threshold
  bool global_phase_ =
      false;  // set by StartGlobal, over global_inject_duration after global_start_
  double global_start_ = 0.0;  // [s] stamp of the first correction after StartGlobal (NaN: none)
};

/// Poses uniform over a map's free space (positions uniform in free cells, headings uniform),
/// kept in proportion to how well a sensor model says they explain the current observation.
class ScanMatchedSampler {
 public:
  /// The grid whose free cells candidates are drawn from (copies their indices).
  void SetMap(const OccupancyGrid& grid);
  /// Draws k poses (systematic resampling) among k * candidates_per_pose candidates scored by
  /// `model` (whose observation must be set), in parallel on `pool`, into poses(). False
  /// without a map or free space, for k < 1, or when no candidate explains the scan.
  bool Sample(int64_t k, int candidates_per_pose, const SensorModel& model, ThreadPool& pool,
              Rng& rng);
  /// Sample with a cheaper first pass when keep < 1: every candidate scored by the squared
  /// distances (clamped at kPrefilterClamp) of `observation`'s beam end points (max-range
  /// readings left out) to the nearest obstacle in a coarse distance field of the map (blocks of
  /// about kPrefilterCell, built at the first use per map), the best max(k, keep x candidates)
  /// then scored by `model` and drawn from as Sample does. keep 1: Sample.
  bool SamplePrefiltered(int64_t k, int candidates_per_pose, const SensorModel& model,
                         const Observation& observation, double keep, ThreadPool& pool, Rng& rng);
  static constexpr double kPrefilterCell = 0.2;   ///< [m]
  static constexpr double kPrefilterClamp = 0.5;  ///< [m]
  /// 3 x k: x, y [m], heading [rad] in the map frame.
  const Eigen::Matrix3Xf& poses() const { return picked_; }

 private:
  /// Candidates uniform over the free space into candidates_ (c of them).
  void DrawCandidates(int64_t c, Rng& rng);
  /// Scores candidates_'s first c columns by `model` and draws k of them into picked_.
  bool ScoreAndDraw(int64_t k, int64_t c, const SensorModel& model, ThreadPool& pool, Rng& rng);
  /// The coarse field of SamplePrefiltered (built on first use).
  const DistanceField& CoarseField();
  const OccupancyGrid* grid_ = nullptr;
  std::vector<int64_t> free_cells_;
  std::unique_ptr<DistanceField> coarse_;
  int coarse_factor_ = 1;  ///< map cells per coarse cell (along each axis)
  Eigen::VectorXf cheap_;
  std::vector<int64_t> order_;
  Eigen::Matrix3Xf candidates_, picked_;  // scratch (allocated at first use)
  Eigen::VectorXd loglik_, weights_, cumulative_;
  Eigen::VectorXi indices_;
};

}  // namespace racecar_mcl::core
