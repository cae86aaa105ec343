// BagReplay (mcl_replay's engine) on bags recorded from the simulator with WriteSimulationBag:
// accuracy against the recorded truth, faults counted, and clear errors for unusable input.
#include "racecar_mcl/ros/bag_replay.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/ros/param_read.h"
#include "racecar_mcl/ros/sim_bag.h"
#include "racecar_mcl/sim/metrics.h"

namespace racecar_mcl {
namespace ros_glue {
namespace {

const std::string kMap = std::string(MCL_SOURCE_DIR) + "/maps/small.yaml";

std::string TempPath(const std::string& name) {
  return std::string(::testing::TempDir()) + "/bag_replay_test_" + std::to_string(::getpid()) +
         "_" + name;
}

/// 20 s of the small map's route under drift odometry, with two repeated scan stamps and three
/// backward odometry messages. Written once.
const std::string& FaultyBag() {
  static const std::string path = [] {
    const std::string p = TempPath("faulty.bag");
    sim::SimulationOptions o;
    o.odometry.condition = sim::OdometryCondition::kDrift;
    o.seed = 3;
    sim::Simulation s(std::make_shared<const OccupancyGrid>(LoadMap(kMap)),
                      sim::LoadRoute(std::string(MCL_SOURCE_DIR) + "/maps/small.route.yaml"), o);
    SimBagOptions b;
    b.duration = 20.0;
    b.repeated_scan_stamps = 2;
    b.backward_odometry = 3;
    EXPECT_EQ(WriteSimulationBag(&s, p, b), 801);
    return p;
  }();
  static const struct Remove {
    ~Remove() { std::remove(path.c_str()); }
  } remove_at_exit;
  return path;
}

void Load(const std::string& overrides, LocalizerOptions* core, RosSettings* ros) {
  const YamlParams file(std::string(MCL_SOURCE_DIR) + "/cfg/sim.yaml");
  const YamlParams top = YamlParams::FromText(
      "map_file: " + kMap + "\nodom_source: topic\nparticles: 1000\nthreads: 1\n" + overrides,
      "test");
  LoadParameters(LayeredParams(top, file), core, ros);
}

TEST(BagReplay, TracksTheRecordedTruthAndCountsFaults) {
  LocalizerOptions core;
  RosSettings ros;
  Load("", &core, &ros);
  ReplayOptions o;
  o.bag = FaultyBag();
  o.reference = "/reference";
  BagReplay replay(core, ros, o);
  long calls = 0, last_done = 0;
  replay.Run([&](long done, long total) {
    ++calls;
    EXPECT_EQ(total, 801);
    EXPECT_GE(done, last_done);
    last_done = done;
  });
  const ReplayCounters& c = replay.counters();
  EXPECT_EQ(c.scans, 801);
  EXPECT_EQ(c.stamps_out_of_order, 2);  // the repeated stamps are dropped
  EXPECT_EQ(c.odom_rejected, 3);        // the backward odometry messages
  EXPECT_EQ(c.processed, 799);
  EXPECT_EQ(c.no_odometry, 0);
  EXPECT_EQ(c.before_reference, 0);
  // Every scan is accounted for.
  EXPECT_EQ(c.processed + c.stamps_out_of_order + c.scans_rejected + c.no_odometry +
                c.no_laser_transform + c.before_reference,
            c.scans);
  EXPECT_EQ(c.reference_missing, 0);
  EXPECT_GT(calls, 10);
  EXPECT_EQ(last_done, 801);
  const sim::Metrics m = sim::ComputeMetrics(replay.ErrorSamples(), sim::MetricsOptions());
  EXPECT_TRUE(m.converged);
  EXPECT_LT(m.converge_s, 1.0);
  EXPECT_LT(m.rmse_xy_m, 0.05);
  EXPECT_LT(m.p95_xy_m, 0.10);
  EXPECT_LT(m.mean_abs_yaw_rad, 0.02);
  for (const ReplayRow& r : replay.rows()) ASSERT_TRUE(r.estimate.IsFinite());
}

// With a tight initial covariance the first estimate stays where it was started: at the first
// reference pose by default, 0.5 m off with an explicit initial pose 0.5 m off.
TEST(BagReplay, StartsWhereItIsTold) {
  LocalizerOptions core;
  RosSettings ros;
  Load("initial_cov_xx: 0.0001\ninitial_cov_yy: 0.0001\ninitial_cov_aa: 0.0001\n", &core, &ros);
  auto first_error = [&](std::optional<Pose2> start) {
    ReplayOptions o;
    o.bag = FaultyBag();
    o.reference = "/reference";
    o.initial_pose = start;
    BagReplay replay(core, ros, o);
    replay.Run();
    const ReplayRow& r = replay.rows().front();
    return std::hypot(r.estimate.x - r.reference.x, r.estimate.y - r.reference.y);
  };
  EXPECT_LT(first_error(std::nullopt), 0.05);
  const double off = first_error(Pose2{4.0 + 0.4, 1.5 + 0.3, 0.0});  // the route starts at (4, 1.5)
  EXPECT_GT(off, 0.4);
  EXPECT_LT(off, 0.6);
}

TEST(BagReplay, ExplainsUnusableInput) {
  LocalizerOptions core;
  RosSettings ros;
  Load("", &core, &ros);
  auto message = [&](const ReplayOptions& o, const RosSettings& r) -> std::string {
    try {
      BagReplay replay(core, r, o);
      replay.Run();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  ReplayOptions o;
  o.bag = TempPath("missing.bag");
  EXPECT_NE(message(o, ros).find("cannot read the bag"), std::string::npos);
  o.bag = FaultyBag();
  o.scan_topic = "/base_scan";
  o.reference = "/reference";
  const std::string no_scans = message(o, ros);
  EXPECT_NE(no_scans.find("no messages on /base_scan"), std::string::npos) << no_scans;
  EXPECT_NE(no_scans.find("/scan (sensor_msgs/LaserScan)"), std::string::npos) << no_scans;
  o.scan_topic = "/scan";
  RosSettings tf_odom = ros;
  tf_odom.odom_source = "tf";  // the bag has /odom but no tf odom -> base_link
  EXPECT_NE(message(o, tf_odom).find("no tf odom -> base_link"), std::string::npos);
  o.reference = "";
  EXPECT_NE(message(o, ros).find("no way to start"), std::string::npos);
  o.reference = "/nothing";
  EXPECT_NE(message(o, ros).find("no reference poses in /nothing"), std::string::npos);
}

}  // namespace
}  // namespace ros_glue
}  // namespace racecar_mcl
