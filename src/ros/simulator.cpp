#include "racecar_mcl/ros/simulator.h"

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/LaserScan.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/ros/conversions.h"
#include "racecar_mcl/ros/sim_messages.h"

namespace racecar_mcl::ros_bridge {
namespace {

// When the simulation falls this far behind its wall-clock schedule [s], it re-bases the
// schedule instead of running a burst to catch up.
constexpr double kMaxLag = 0.25;

}  // namespace

Simulator::Simulator(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), settings_(LoadSimulatorSettings(pnh)) {
  auto grid = std::make_shared<const core::OccupancyGrid>(core::LoadMap(settings_.map_file));
  std::vector<sim::Waypoint> route;
  if (settings_.use_route) route = sim::LoadRoute(settings_.route_file);
  sim_ = std::make_unique<sim::Simulation>(grid, route, settings_.sim);

  if (settings_.publish_clock) {
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
    start_stamp_ = ros::Time(settings_.start_time);
    bool use_sim_time = false;
    ros::param::get("/use_sim_time", use_sim_time);
    if (!use_sim_time) {
      ROS_WARN(
          "racecar_mcl simulator: publishing /clock but /use_sim_time is not set: other "
          "nodes will not follow the simulation's time");
    }
  } else {
    start_stamp_ = settings_.start_time_set ? ros::Time(settings_.start_time) : ros::Time::now();
    if (settings_.rate != 1.0) {
      ROS_WARN(
          "racecar_mcl simulator: ~rate %.2f without /clock: stamps run %s than the wall "
          "clock",
          settings_.rate, settings_.rate > 1.0 || settings_.rate == 0.0 ? "faster" : "slower");
    }
  }
  odom_pub_ = nh_.advertise<nav_msgs::Odometry>("odom", 50);
  scan_pub_ = nh_.advertise<sensor_msgs::LaserScan>("scan", 10);
  truth_pub_ = nh_.advertise<nav_msgs::Odometry>("sim/ground_truth", 100);
  if (settings_.send_initial_pose) {
    initial_pose_pub_ =
        nh_.advertise<geometry_msgs::PoseWithCovarianceStamped>("initialpose", 1, /*latch=*/true);
  }
  cmd_sub_ = nh_.subscribe("cmd_vel", 10, &Simulator::OnCommand, this);
  teleport_sub_ = nh_.subscribe("sim/teleport", 2, &Simulator::OnTeleport, this);
  // Every key before the first subscription: a latched message's callback may run at once and
  // must not see the map being filled (ThreadSanitizer caught that).
  for (const std::string& topic : settings_.wait_for) ready_[topic] = false;
  for (const std::string& topic : settings_.wait_for) {
    ready_subs_.push_back(
        nh_.subscribe<std_msgs::Bool>(topic, 1, [this, topic](const std_msgs::Bool::ConstPtr& msg) {
          std::lock_guard<std::mutex> lock(ready_mutex_);
          ready_[topic] = msg->data;
        }));
  }
  if (!settings_.lockstep_topic.empty()) {
    lockstep_sub_ = nh_.subscribe<racecar_mcl::FilterStatus>(
        settings_.lockstep_topic, 10, [this](const racecar_mcl::FilterStatus::ConstPtr& msg) {
          {
            std::lock_guard<std::mutex> lock(lockstep_mutex_);
            if (msg->header.stamp > answered_stamp_) answered_stamp_ = msg->header.stamp;
          }
          lockstep_cv_.notify_all();
        });
  }
  static_broadcaster_.sendTransform(TransformMessage(
      start_stamp_, settings_.base_frame, settings_.laser_frame, settings_.sim.laser_mount));
  ROS_INFO(
      "racecar_mcl simulator: map %s, %s, odometry noise '%s', slip '%s', %s scans, seed %lu, "
      "rate %.1fx",
      settings_.map_file.c_str(),
      settings_.use_route ? ("route " + settings_.route_file).c_str() : "no route (/cmd_vel)",
      sim::ToString(settings_.sim.odometry.condition),
      sim::ToString(settings_.sim.vehicle.slip.condition),
      settings_.sim.lidar.time_increment > 0.0 ? "sweeping" : "instantaneous",
      static_cast<unsigned long>(settings_.sim.seed), settings_.rate);
  thread_ = std::thread(&Simulator::Run, this);
}

Simulator::~Simulator() {
  // No callback may run on the members destroyed below (ready_ goes before ready_subs_).
  cmd_sub_.shutdown();
  teleport_sub_.shutdown();
  for (ros::Subscriber& s : ready_subs_) s.shutdown();
  lockstep_sub_.shutdown();
  {
    std::lock_guard<std::mutex> lock(lockstep_mutex_);
    stop_ = true;
  }
  lockstep_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

ros::Time Simulator::StampOf(int64_t tick) const {
  // Integer nanoseconds: no drift however long the run.
  const int64_t ns = tick * 1000000000LL / settings_.sim.step_rate;
  return start_stamp_ + ros::Duration().fromNSec(ns);
}

void Simulator::OnCommand(const geometry_msgs::Twist::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(sim_mutex_);
  const double steering =
      sim::SteeringForYawRate(msg->linear.x, msg->angular.z, settings_.sim.vehicle.wheelbase, 0.0);
  if (!sim_->Command(msg->linear.x, steering)) {
    ++rejected_commands_;
    ROS_WARN_THROTTLE(5.0, "racecar_mcl simulator: non-finite /cmd_vel ignored (%ld so far)",
                      static_cast<long>(rejected_commands_));
  }
}

bool Simulator::WaitUntilReady() {
  const auto start = std::chrono::steady_clock::now();
  while (!stop_ && ros::ok()) {
    std::string waiting;
    {
      std::lock_guard<std::mutex> lock(ready_mutex_);
      for (const auto& r : ready_) {
        if (!r.second) waiting += (waiting.empty() ? "" : ", ") + r.first;
      }
    }
    if (waiting.empty()) {
      if (!ready_.empty()) {
        ROS_INFO("racecar_mcl simulator: everything ready after %.1f s of wall time",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      }
      return true;
    }
    ROS_INFO_THROTTLE(5.0, "racecar_mcl simulator: waiting for %s", waiting.c_str());
    if (settings_.publish_clock) {  // keeps other nodes' clocks at tick 0 meanwhile
      rosgraph_msgs::Clock clock;
      clock.clock = StampOf(0);
      clock_pub_.publish(clock);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

void Simulator::OnTeleport(const geometry_msgs::PoseStamped::ConstPtr& msg) {
  core::Pose2 p;
  std::string why;
  if (msg->header.frame_id != settings_.map_frame || !ToPose2(msg->pose, &p, &why)) {
    ROS_WARN("racecar_mcl simulator: teleport refused: need a valid pose in frame %s",
             settings_.map_frame.c_str());
    return;
  }
  std::lock_guard<std::mutex> lock(sim_mutex_);
  if (!sim_->Teleport(p)) {
    ROS_WARN("racecar_mcl simulator: teleport to (%.2f, %.2f) refused: not free space", p.x, p.y);
    return;
  }
  ROS_INFO("racecar_mcl simulator: teleported to (%.2f, %.2f, %.2f)", p.x, p.y, p.theta);
}

void Simulator::Run() {
  using Clock = std::chrono::steady_clock;
  const double tick_wall =
      settings_.rate > 0.0 ? 1.0 / (settings_.sim.step_rate * settings_.rate) : 0.0;
  auto schedule_start = Clock::now();
  int64_t schedule_tick = 0;
  bool finished = false;
  if (!WaitUntilReady()) return;
  {
    std::lock_guard<std::mutex> lock(sim_mutex_);
    PublishTick();  // tick 0
  }
  while (!stop_ && ros::ok()) {
    if (finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    if (tick_wall > 0.0) {
      const auto due = schedule_start + std::chrono::duration<double>(
                                            tick_wall * (sim_->tick() + 1 - schedule_tick));
      const auto now = Clock::now();
      if (now < due) {
        std::this_thread::sleep_until(due);
      } else if (std::chrono::duration<double>(now - due).count() > kMaxLag) {
        ROS_WARN_THROTTLE(10.0, "racecar_mcl simulator: cannot keep up with rate %.1f",
                          settings_.rate);
        schedule_start = now;
        schedule_tick = sim_->tick();
      }
    }
    bool scan_next = false;
    {
      std::lock_guard<std::mutex> lock(sim_mutex_);
      sim_->Step();
      scan_next = sim_->scan_due();
    }
    if (scan_next && !settings_.lockstep_topic.empty() && !pending_scan_.isZero()) {
      // The previous scan is answered before this one goes out. Not right after the scan
      // itself: the localizer needs the odometry that follows a scan to place it.
      WaitForLocalizer(pending_scan_);
      // The wall schedule restarts after each wait: lockstep is not falling behind.
      schedule_start = Clock::now();
      schedule_tick = sim_->tick() - 1;
    }
    std::lock_guard<std::mutex> lock(sim_mutex_);
    PublishTick();
    // The scan's own stamp (its first beam: earlier than this tick with a sweeping lidar), the
    // one the localizer's status answers with.
    if (scan_next) pending_scan_ = StampOf(sim_->scan_tick());
    if (settings_.duration > 0.0 && sim_->time() >= settings_.duration) {
      finished = true;
      ROS_INFO("racecar_mcl simulator: %.1f s of sim time done; holding the last state",
               sim_->time());
    }
  }
}

void Simulator::WaitForLocalizer(const ros::Time& scan_stamp) {
  std::unique_lock<std::mutex> lock(lockstep_mutex_);
  if (answered_stamp_.isZero()) return;  // the localizer has not answered a scan yet
  const bool answered =
      lockstep_cv_.wait_for(lock, std::chrono::duration<double>(settings_.lockstep_timeout),
                            [&] { return stop_ || answered_stamp_ >= scan_stamp; });
  if (!answered) {
    // Not ROS_WARN_THROTTLE: its period is in ROS time, which stands still meanwhile.
    if (++lockstep_timeouts_ % 100 == 1) {
      ROS_WARN(
          "racecar_mcl simulator: no %s for the scan at %.3f within %.1f s of wall time (%ld "
          "scans so far): stepping on",
          settings_.lockstep_topic.c_str(), scan_stamp.toSec(), settings_.lockstep_timeout,
          static_cast<long>(lockstep_timeouts_));
    }
  }
}

void Simulator::PublishTick() {
  const sim::Simulation& s = *sim_;
  const ros::Time stamp = StampOf(s.tick());
  if (settings_.publish_clock) {
    rosgraph_msgs::Clock clock;
    clock.clock = stamp;
    clock_pub_.publish(clock);
  }
  if (s.collisions() > reported_collisions_) {
    reported_collisions_ = s.collisions();
    ROS_WARN_THROTTLE(5.0, "racecar_mcl simulator: the car hit an obstacle and stopped (%ld steps)",
                      static_cast<long>(reported_collisions_));
  }
  if (s.odom_due()) {
    const nav_msgs::Odometry odom =
        OdometryMessage(s, stamp, settings_.odom_frame, settings_.base_frame);
    if (settings_.publish_odom_tf) {
      tf_broadcaster_.sendTransform(
          TransformMessage(stamp, settings_.odom_frame, settings_.base_frame, s.odom_pose()));
    }
    odom_pub_.publish(odom);
  }
  if (s.odom_due() || s.scan_due() || s.sweep_started()) {  // the truth at every scan stamp
    nav_msgs::Odometry truth;
    truth.header.stamp = stamp;
    truth.header.frame_id = settings_.map_frame;
    truth.child_frame_id = settings_.base_frame;
    truth.pose.pose = ToPoseMsg(s.truth());
    truth.twist.twist.linear.x = s.true_speed();
    truth.twist.twist.angular.z = s.true_yaw_rate();
    truth_pub_.publish(truth);
    tf_broadcaster_.sendTransform(
        TransformMessage(stamp, settings_.map_frame, settings_.ground_truth_frame, s.truth()));
  }
  if (s.scan_due()) {
    scan_pub_.publish(ScanMessage(s, StampOf(s.scan_tick()), settings_.laser_frame));
  }
  if (settings_.send_initial_pose && !initial_pose_sent_ &&
      s.time() >= settings_.initial_pose_delay) {
    PublishInitialPose(stamp);
  }
}

void Simulator::PublishInitialPose(const ros::Time& stamp) {
  const core::Pose2& t = sim_->truth();
  const core::Pose2& d = settings_.initial_pose_offset;
  geometry_msgs::PoseWithCovarianceStamped msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = settings_.map_frame;
  msg.pose.pose = ToPoseMsg(core::Pose2{t.x + d.x, t.y + d.y, core::WrapAngle(t.theta + d.theta)});
  msg.pose.covariance[0] = settings_.initial_cov[0];
  msg.pose.covariance[7] = settings_.initial_cov[1];
  msg.pose.covariance[35] = settings_.initial_cov[2];
  initial_pose_pub_.publish(msg);
  initial_pose_sent_ = true;
  ROS_INFO("racecar_mcl simulator: initial pose sent, (%.2f, %.2f) m and %.2f rad off the truth",
           d.x, d.y, d.theta);
}

}  // namespace racecar_mcl::ros_bridge
