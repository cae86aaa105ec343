// Helpers shared by the rostest checkers (localizer_rostest, sim_rostest, global_rostest).
#pragma once

#include <geometry_msgs/Pose.h>
#include <ros/ros.h>

#include <functional>

#include "racecar_mcl/core/pose2.h"

namespace racecar_mcl {
namespace rostest_util {

/// Polls `done` every 20 ms for up to `timeout` s of wall time (sim time may not run).
inline bool WaitFor(const std::function<bool()>& done, double timeout) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout);
  while (ros::ok() && ros::WallTime::now() < end) {
    if (done()) return true;
    ros::WallDuration(0.02).sleep();
  }
  return done();
}

/// x, y and yaw of a pose message.
inline Pose2 FromMsg(const geometry_msgs::Pose& p) {
  const auto& q = p.orientation;
  return Pose2{p.position.x, p.position.y, YawFromQuaternion(q.x, q.y, q.z, q.w)};
}

}  // namespace rostest_util
}  // namespace racecar_mcl
