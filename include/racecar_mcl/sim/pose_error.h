// Localization error against ground truth, and a time-indexed buffer of true poses to look the
// truth up at an estimate's stamp. ROS-free; used by the evaluator nodelet and the rostests.
#pragma once

#include <deque>

#include "racecar_mcl/core/pose2.h"

namespace racecar_mcl {
namespace sim {

/// Estimate minus truth. x, y, distance [m] in the map frame; theta [rad] wrapped to (-pi, pi];
/// along_track / cross_track [m]: the position error in the true car frame (x forward, y left),
/// so cross_track is the lateral error a path tracker feels.
struct PoseError {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  double distance = 0.0;
  double along_track = 0.0;
  double cross_track = 0.0;
};

/// Both poses in the same (map) frame [m, rad].
PoseError ComputePoseError(const Pose2& truth, const Pose2& estimate);

/// Poses at strictly increasing times [s], kept for `horizon` seconds behind the newest.
/// Lookups between two samples interpolate linearly (heading along the shorter arc).
class TrajectoryBuffer {
 public:
  enum class Lookup { kOk, kTooOld, kNotYet, kEmpty };

  /// `horizon` [s] > 0; `max_gap` [s]: two samples farther apart than this are not
  /// interpolated between (kNotYet / kTooOld is reported instead of guessing).
  explicit TrajectoryBuffer(double horizon = 10.0, double max_gap = 0.1);

  /// False (and nothing stored) for a non-finite pose or time, or a time not after the newest.
  bool Insert(double t, const Pose2& pose);
  /// The pose at time t [s] into *out when kOk: exact at a sample, interpolated between two.
  /// kNotYet: t is after the newest sample; kTooOld: before the oldest kept one, or inside a gap
  /// longer than max_gap.
  Lookup At(double t, Pose2* out) const;
  void Clear() { samples_.clear(); }
  bool empty() const { return samples_.empty(); }
  /// Time of the newest sample [s]; only when !empty().
  double newest() const { return samples_.back().t; }
  size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    double t;
    Pose2 pose;
  };
  double horizon_;
  double max_gap_;
  std::deque<Sample> samples_;
};

}  // namespace sim
}  // namespace racecar_mcl
