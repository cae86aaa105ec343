// sim_rostest: rostests of the simulator with the localizer and the evaluator (sim_*.test).
//
// SimLocalize.* (sim_localize_*.test: sim.launch on maps/small.yaml under one odometry-noise
// condition): the localizer converges from the simulator's offset initial pose and tracks the
// car; the evaluator's PoseError agrees with the error recomputed here from the ground truth
// and the published estimates. Private parameters: ~duration [s of sim time to watch after the
// initial pose], ~p95_limit [m], ~converge_limit [s], ~max_limit [m] (0: unchecked).
// sim_racing.test runs it at 8 m/s on a race track, with the sweeping lidar and wheel slip.
//
// SimDeterminism.* (sim_determinism.test: simulators in namespaces a, b (same seed) and c
// (another seed)): a and b publish identical ground truth, odometry and scans, message by
// message; c's truth is the same, its noisy odometry and scans are not.
// Measured figures are printed on lines starting with "[metrics]".
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <racecar_mcl/PoseError.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Bool.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "racecar_mcl/core/pose2.h"
#include "racecar_mcl/sim/metrics.h"
#include "racecar_mcl/sim/pose_error.h"
#include "rostest_util.h"

namespace racecar_mcl {
namespace {

using rostest_util::FromMsg;
using rostest_util::WaitFor;

// Convergence as scripts/mcl_report.py (and sim::ComputeMetrics) defines it: position and
// heading errors below these for kHold s in a row.
constexpr double kConvergedXy = 0.10;     // [m]
constexpr double kConvergedYaw = 0.05;    // [rad]
constexpr double kHold = 1.0;             // [s]
constexpr double kStartupTimeout = 60.0;  // [s] wall: nodes up, map loaded (generous)

struct ErrorSample {
  double stamp;
  racecar_mcl::PoseError error;
};

TEST(SimLocalize, ConvergesAndTracks) {
  ros::NodeHandle nh, pnh("~");
  const double duration = pnh.param("duration", 20.0);
  const double p95_limit = pnh.param("p95_limit", 0.15);
  const double converge_limit = pnh.param("converge_limit", 1.0);
  // [m] the largest error after convergence (racing: "never lost"); <= 0: not checked.
  const double max_limit = pnh.param("max_limit", 0.0);

  std::mutex mutex;
  std::vector<ErrorSample> errors;
  std::map<double, core::Pose2> truth, estimates;
  double t0 = std::nan("");
  auto error_sub = nh.subscribe<racecar_mcl::PoseError>(
      "/sim/pose_error", 1000, [&](const racecar_mcl::PoseError::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        errors.push_back(ErrorSample{m->header.stamp.toSec(), *m});
      });
  auto truth_sub = nh.subscribe<nav_msgs::Odometry>(
      "/sim/ground_truth", 1000, [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        truth[m->header.stamp.toSec()] = FromMsg(m->pose.pose);
      });
  auto estimate_sub = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
      "/particle_filter/pose", 1000,
      [&](const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        estimates[m->header.stamp.toSec()] = FromMsg(m->pose.pose);
      });
  auto initial_sub = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
      "/initialpose", 1, [&](const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        if (std::isnan(t0)) t0 = m->header.stamp.toSec();
      });
  // The simulator waits for this (its ~wait_for) so that nothing is missed here.
  ros::Publisher ready = nh.advertise<std_msgs::Bool>("/test/ready", 1, /*latch=*/true);
  ASSERT_TRUE(WaitFor(
      [&] {
        return error_sub.getNumPublishers() > 0 && truth_sub.getNumPublishers() > 0 &&
               estimate_sub.getNumPublishers() > 0 && initial_sub.getNumPublishers() > 0;
      },
      kStartupTimeout))
      << "simulator, localizer or evaluator not up";
  std_msgs::Bool go;
  go.data = true;
  ready.publish(go);

  // Sim time runs at the launch file's rate; allow 10x the nominal wall time.
  const bool watched = WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return !std::isnan(t0) && !errors.empty() && errors.back().stamp - t0 >= duration;
      },
      kStartupTimeout + 10.0 * duration);
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_TRUE(watched) << "only " << errors.size() << " PoseError messages";

  // Scans become estimates and estimates errors (40 Hz), none is NaN. On a busy machine the
  // localizer's one-slot queue replaces scans it could not start on (counted on its
  // diagnostics), so only most of them are required here.
  const size_t expected = static_cast<size_t>(duration * 40.0);
  EXPECT_GE(errors.size(), expected * 3 / 4) << "scans lost between simulator and evaluator";
  for (const ErrorSample& e : errors) {
    ASSERT_TRUE(std::isfinite(e.error.distance) && std::isfinite(e.error.theta));
  }

  // The evaluator's numbers are estimate minus truth at the same stamp (the simulator publishes
  // the truth at every scan stamp, so no interpolation is involved).
  int checked = 0;
  for (const ErrorSample& e : errors) {
    const auto t = truth.find(e.stamp), est = estimates.find(e.stamp);
    if (t == truth.end() || est == estimates.end()) continue;
    const sim::PoseError mine = sim::ComputePoseError(t->second, est->second);
    ASSERT_NEAR(e.error.x, mine.x, 1e-6);
    ASSERT_NEAR(e.error.y, mine.y, 1e-6);
    ASSERT_NEAR(e.error.theta, mine.theta, 1e-6);
    ASSERT_NEAR(e.error.cross_track, mine.cross_track, 1e-6);
    ++checked;
  }
  EXPECT_GE(checked, static_cast<int>(errors.size() * 9 / 10));

  // Convergence and the error figures, with the report's definitions (sim::ComputeMetrics):
  // the first error of a kHold-long run of good ones, statistics from there on.
  std::vector<sim::ErrorSample> samples;
  for (const ErrorSample& e : errors) {
    samples.push_back(
        sim::ErrorSample{e.stamp - t0, e.error.distance, e.error.theta, std::nan("")});
  }
  sim::MetricsOptions mo;
  mo.converge_xy = kConvergedXy;
  mo.converge_yaw = kConvergedYaw;
  mo.converge_hold = kHold;
  const sim::Metrics m = sim::ComputeMetrics(samples, mo);
  ASSERT_TRUE(m.converged) << "never converged";
  const double converge_s = m.converge_s, rmse = m.rmse_xy_m, p95 = m.p95_xy_m;
  const double max_xy = m.max_xy_m;
  std::printf("[metrics] converge_s %.3f rmse_xy_m %.4f p95_xy_m %.4f max_xy_m %.4f errors %zu\n",
              converge_s, rmse, p95, max_xy, errors.size());
  RecordProperty("p95_xy_mm", static_cast<int>(std::lround(p95 * 1000)));
  EXPECT_LE(converge_s, converge_limit);
  EXPECT_LT(p95, p95_limit);
  if (max_limit > 0.0) {
    EXPECT_LE(max_xy, max_limit);
  }
}

/// The first `n` messages of one simulator's outputs.
struct Recording {
  std::vector<nav_msgs::Odometry> truth, odom;
  std::vector<sensor_msgs::LaserScan> scans;
};

TEST(SimDeterminism, SameSeedSameRun) {
  ros::NodeHandle nh;
  const std::vector<std::string> names = {"a", "b", "c"};
  std::map<std::string, Recording> rec;
  std::mutex mutex;
  std::vector<ros::Subscriber> subs;
  for (const std::string& n : names) {
    Recording* r = &rec[n];
    subs.push_back(nh.subscribe<nav_msgs::Odometry>(
        "/" + n + "/sim/ground_truth", 2000, [&mutex, r](const nav_msgs::Odometry::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex);
          r->truth.push_back(*m);
        }));
    subs.push_back(nh.subscribe<nav_msgs::Odometry>(
        "/" + n + "/odom", 2000, [&mutex, r](const nav_msgs::Odometry::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex);
          r->odom.push_back(*m);
        }));
    subs.push_back(nh.subscribe<sensor_msgs::LaserScan>(
        "/" + n + "/scan", 2000, [&mutex, r](const sensor_msgs::LaserScan::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex);
          r->scans.push_back(*m);
        }));
  }
  ros::Publisher ready = nh.advertise<std_msgs::Bool>("/test/ready", 1, /*latch=*/true);
  ASSERT_TRUE(WaitFor(
      [&] {
        for (const auto& s : subs) {
          if (s.getNumPublishers() == 0) return false;
        }
        return true;
      },
      kStartupTimeout));
  std_msgs::Bool go;
  go.data = true;
  ready.publish(go);
  constexpr size_t kScans = 80;  // 2 s of scans
  ASSERT_TRUE(WaitFor(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        for (const auto& n : names) {
          if (rec[n].scans.size() < kScans) return false;
        }
        return true;
      },
      kStartupTimeout));
  std::lock_guard<std::mutex> lock(mutex);
  // The simulators share ~start_time, so equal ticks have equal stamps. Messages are matched
  // by stamp: a publisher's queue may drop one when this process falls behind on a busy
  // machine, and that must not shift the comparison.
  auto by_stamp = [](const auto& v) {
    std::map<int64_t, size_t> m;
    for (size_t k = 0; k < v.size(); ++k) m[v[k].header.stamp.toNSec()] = k;
    return m;
  };
  const Recording &a = rec["a"], &b = rec["b"], &c = rec["c"];
  size_t scans_compared = 0, scans_differ = 0;
  const auto b_scans = by_stamp(b.scans), c_scans = by_stamp(c.scans);
  for (const auto& s : a.scans) {
    const auto ib = b_scans.find(s.header.stamp.toNSec());
    const auto ic = c_scans.find(s.header.stamp.toNSec());
    if (ib == b_scans.end() || ic == c_scans.end()) continue;
    ASSERT_EQ(s.ranges, b.scans[ib->second].ranges) << "stamp " << s.header.stamp;
    scans_differ += s.ranges != c.scans[ic->second].ranges;
    ++scans_compared;
  }
  const auto b_truth = by_stamp(b.truth), c_truth = by_stamp(c.truth);
  size_t truth_compared = 0;
  for (const auto& m : a.truth) {
    const auto ib = b_truth.find(m.header.stamp.toNSec());
    const auto ic = c_truth.find(m.header.stamp.toNSec());
    if (ib == b_truth.end() || ic == c_truth.end()) continue;
    ASSERT_EQ(m.pose.pose.position.x, b.truth[ib->second].pose.pose.position.x);
    ASSERT_EQ(m.pose.pose.orientation.z, b.truth[ib->second].pose.pose.orientation.z);
    ASSERT_EQ(m.pose.pose.position.x, c.truth[ic->second].pose.pose.position.x);
    ++truth_compared;
  }
  const auto b_odom = by_stamp(b.odom), c_odom = by_stamp(c.odom);
  size_t odom_compared = 0, odom_differ = 0;
  for (const auto& m : a.odom) {
    const auto ib = b_odom.find(m.header.stamp.toNSec());
    const auto ic = c_odom.find(m.header.stamp.toNSec());
    if (ib == b_odom.end() || ic == c_odom.end()) continue;
    ASSERT_EQ(m.pose.pose.position.x, b.odom[ib->second].pose.pose.position.x);
    ASSERT_EQ(m.pose.pose.position.y, b.odom[ib->second].pose.pose.position.y);
    odom_differ += m.pose.pose.position.x != c.odom[ic->second].pose.pose.position.x;
    ++odom_compared;
  }
  std::printf(
      "[metrics] compared %zu scans, %zu truth, %zu odometry messages; the other seed "
      "differs in %zu scans, %zu odometry\n",
      scans_compared, truth_compared, odom_compared, scans_differ, odom_differ);
  EXPECT_GE(scans_compared, kScans * 3 / 4);
  EXPECT_GE(odom_compared, kScans * 3 / 4);
  EXPECT_GE(truth_compared, kScans * 3 / 4);
  EXPECT_EQ(scans_differ, scans_compared);         // every scan has its own noise
  EXPECT_GE(odom_differ, odom_compared * 9 / 10);  // all but the first (the car at rest)
}

}  // namespace
}  // namespace racecar_mcl

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "sim_rostest");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return result;
}
