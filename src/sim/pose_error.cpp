#include "racecar_mcl/sim/pose_error.h"

#include <cmath>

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

}  // namespace sim
}  // namespace racecar_mcl
