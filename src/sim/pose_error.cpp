#include "racecar_mcl/sim/pose_error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace racecar_mcl {
namespace sim {

PoseError ComputePoseError(const Pose2& truth, const Pose2& estimate) {
  PoseError e;
  e.x = estimate.x - truth.x;
  e.y = estimate.y - truth.y;
  e.theta = WrapAngle(estimate.theta - truth.theta);
  e.distance = std::hypot(e.x, e.y);
  const double c = std::cos(truth.theta), s = std::sin(truth.theta);
  e.along_track = c * e.x + s * e.y;
  e.cross_track = -s * e.x + c * e.y;
  return e;
}

TrajectoryBuffer::TrajectoryBuffer(double horizon, double max_gap)
    : horizon_(horizon), max_gap_(max_gap) {
  if (!(horizon > 0.0) || !(max_gap > 0.0) || !std::isfinite(horizon) || !std::isfinite(max_gap)) {
    throw std::invalid_argument("TrajectoryBuffer: horizon and max_gap must be finite and > 0");
  }
}

bool TrajectoryBuffer::Insert(double t, const Pose2& pose) {
  if (!std::isfinite(t) || !pose.IsFinite()) return false;
  if (!samples_.empty() && !(t > samples_.back().t)) return false;
  samples_.push_back(Sample{t, pose});
  while (samples_.front().t < t - horizon_) samples_.pop_front();
  return true;
}

TrajectoryBuffer::Lookup TrajectoryBuffer::At(double t, Pose2* out) const {
  if (samples_.empty()) return Lookup::kEmpty;
  if (!std::isfinite(t) || t < samples_.front().t) return Lookup::kTooOld;
  if (t > samples_.back().t) return Lookup::kNotYet;
  // First sample at or after t.
  const auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                                   [](const Sample& s, double v) { return s.t < v; });
  if (it->t == t) {
    *out = it->pose;
    return Lookup::kOk;
  }
  const Sample& b = *it;
  const Sample& a = *(it - 1);  // exists: t > front().t here
  if (b.t - a.t > max_gap_) return Lookup::kTooOld;
  const double f = (t - a.t) / (b.t - a.t);
  out->x = a.pose.x + f * (b.pose.x - a.pose.x);
  out->y = a.pose.y + f * (b.pose.y - a.pose.y);
  out->theta = WrapAngle(a.pose.theta + f * WrapAngle(b.pose.theta - a.pose.theta));
  return Lookup::kOk;
}

}  // namespace sim
}  // namespace racecar_mcl
