// Localization error against ground truth (the truth at an estimate's stamp comes from a
// PoseBuffer, core/pose_buffer.h). ROS-free; used by the evaluator, mcl_replay and the rostests.
#pragma once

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

}  // namespace sim
}  // namespace racecar_mcl
