#include "racecar_mcl/ros/localizer.h"

#include <stdexcept>

namespace racecar_mcl::ros_bridge {

Localizer::Parameters Localizer::Load(const ros::NodeHandle& pnh) {
  Parameters p;
  for (const std::string& note : LoadParameters(pnh, &p.options, &p.settings)) {
    ROS_WARN("racecar_mcl: %s", note.c_str());
  }
  return p;
}

Localizer::Localizer(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh),
      pnh_(pnh),
      params_(Load(pnh_)),
      odom_topic_(nh_.resolveName("odom")),
      diagnostics_(nh_),
      mailbox_(params_.options),
      core_(std::make_unique<core::LocalizerCore>(params_.options)),
      tf_buffer_(ros::Duration(30.0)),
      tf_listener_(tf_buffer_),
      outputs_(nh_, pnh_, settings_),
      maps_(&mailbox_, &diagnostics_.counters()),
      scan_path_(
          settings_.base_frame, settings_.odom_frame,
          ScanSources{
              [this](const std::string& target, const std::string& source, const ros::Time& stamp) {
                return LookupTransform(tf_buffer_, target, source, stamp, settings_.tf_timeout);
              },
              std::nullopt, settings_.odom_source == OdomSource::kTopic ? &odometry_ : nullptr,
              [this] {
                // Worker thread, before the scan's lookups.
                tf_buffer_.clear();  // keeps static transforms (tf2 ignores a clear)
                odometry_.Clear();
                outputs_.ResetTime();
              },
              /*odometry_path=*/true}),
      inputs_(nh_, pnh_, settings_,
              LocalizerInputs::Targets{&mailbox_, &odometry_, &tf_buffer_, &outputs_, &maps_,
                                       &diagnostics_.counters()}) {
  if (settings_.use_initial_pose) {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int k = 0; k < 3; ++k) cov(k, k) = settings_.initial_cov[k];
    std::string why;
    const core::Pose2 p{settings_.initial_pose[0], settings_.initial_pose[1],
                        settings_.initial_pose[2]};
    if (!core_->SetInitialPose(p, cov, &why)) {
      throw std::invalid_argument("initial pose parameters rejected: " + why);
    }
  }
  try {
    inputs_.Subscribe();
    if (settings_.map_source == MapSource::kFile) {
      maps_.LoadFileAsync(nh_, settings_.map_file, settings_.map_frame, params_.options);
    }
    worker_ = std::thread([this] { WorkerLoop(); });
    const core::LocalizerOptions& o = params_.options;
    ROS_INFO("racecar_mcl: %d particles, %d beams, raycaster asked for %s, tf %s, odometry from %s",
             o.filter.particles, o.scan.max_beams, o.map.raycaster.c_str(),
             settings_.tf_mode == TfMode::kMapToOdom ? "map_to_odom" : "map_to_base",
             settings_.odom_source == OdomSource::kTf ? "tf" : "topic");
    inputs_.StartReconfigure(o);
    diagnostics_.Start(settings_.diagnostics_period);
  } catch (...) {
    Shutdown();  // no thread may outlive a constructor that failed
    throw;
  }
}

Localizer::~Localizer() { Shutdown(); }

void Localizer::Shutdown() {
  // No callback may run on the members destroyed after this (the mailbox, the counters, the
  // odometry input, ...): shutting each one down waits for its callback in progress.
  inputs_.Shutdown();
  diagnostics_.Stop();
  mailbox_.Stop();
  if (worker_.joinable()) worker_.join();
  maps_.Join();  // after the worker, which may start a build (a reconfiguration)
}

// ---- worker --------------------------------------------------------------------------------

void Localizer::WorkerLoop() {
  LocalizerMailbox::Delivery d;
  while (mailbox_.Take(&d)) {
    Apply(d);
    if (d.scan) {
      try {
        Process(*d.scan, d.scan_received);
      } catch (const std::exception& e) {
        ROS_ERROR_THROTTLE(5.0, "racecar_mcl: update failed: %s", e.what());
      }
    }
    diagnostics_.TakeSnapshot(*core_);
  }
}

void Localizer::Apply(const LocalizerMailbox::Delivery& d) {
  bool global = d.global;
  if (d.map) {
    core_->SetMap(d.map);
    mailbox_.MapInstalled(d.map, core_->map_bundle());  // with the sensor model in force
    ++diagnostics_.counters().maps_installed;
    outputs_.PublishReady(true);
    if (settings_.global_localization_at_start && !core_->initialized() && !d.has_pose) {
      ROS_INFO("racecar_mcl: no initial pose: global localization over the map");
      global = true;
    }
  }
  if (d.options) {
    const bool rebuild = core_->Apply(*d.options);
    ROS_INFO("racecar_mcl: reconfigured: %d particles, %d beams, squash %.2f",
             d.options->options.filter.particles, d.options->options.scan.max_beams,
             d.options->options.sensor.squash);
    if (rebuild && d.grid) maps_.BuildAsync(d.grid, d.options->options, "reconfiguration");
  }
  if (d.has_pose) {
    std::string why;
    if (!core_->SetInitialPose(d.pose, d.cov, &why)) {
      ++diagnostics_.counters().initial_poses_rejected;
      ROS_WARN("racecar_mcl: initial pose rejected: %s", why.c_str());
    }
  }
  if (global && !core_->SetGlobal()) {
    ROS_WARN("racecar_mcl: global localization needs a map: request ignored");
  }
}

void Localizer::Process(const sensor_msgs::LaserScan& scan, const ros::WallTime& received) {
  LocalizerDiagnostics::Counters& counters = diagnostics_.counters();
  const ScanOutcome out = scan_path_.Process(scan, core_.get());
  if (out.time_jump > 0.0) {
    ++counters.time_jumps;
    ROS_WARN("racecar_mcl: time jumped back by %.2f s: clearing tf and odometry history",
             out.time_jump);
  }
  using Input = ScanOutcome::Status;
  switch (out.status) {
    case Input::kProcessed:
      break;
    case Input::kNoFrameId:
      ++counters.tf_failures;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: scan without frame_id rejected");
      return;
    case Input::kNoLaserTransform:
      ++counters.tf_failures;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: no transform %s -> %s at the scan time: %s",
                        settings_.base_frame.c_str(), scan.header.frame_id.c_str(),
                        out.why.c_str());
      return;
    case Input::kBadLaserTransform:
      ++counters.tf_failures;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: bad laser transform: %s", out.why.c_str());
      return;
    case Input::kNoOdometryTransform:
      ++counters.tf_failures;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: no odometry (%s -> %s) at the scan time: %s",
                        settings_.odom_frame.c_str(), settings_.base_frame.c_str(),
                        out.why.c_str());
      return;
    case Input::kNoOdometryYet:
      ++counters.odometry_missing;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: no odometry received yet on %s", odom_topic_.c_str());
      return;
    case Input::kOdometryAway:
      ++counters.odometry_missing;
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: odometry is %.2f s away from the scan time",
                        out.odometry_away);
      return;
  }
  const core::UpdateResult& r = out.update;
  const char* result = "updated";
  using Status = core::UpdateResult::Status;
  switch (r.status) {
    case Status::kNoMap:
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: waiting for the map");
      return;
    case Status::kNoInitialPose:
      ROS_INFO_THROTTLE(10.0, "racecar_mcl: waiting for an initial pose (RViz 2D Pose Estimate)");
      return;
    case Status::kScanRejected:
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: scan rejected: %s", r.message.c_str());
      return;
    case Status::kStampOutOfOrder:
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: scan with an old or repeated stamp dropped");
      return;
    case Status::kBadOdometry:
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: %s", r.message.c_str());
      return;
    case Status::kCorrectionRejected:
      ROS_WARN_THROTTLE(5.0, "racecar_mcl: no particle explains the scan: weights kept");
      result = "correction_rejected";
      break;
    case Status::kStationary:  // the estimate is republished for the new scan time
      result = "stationary";
      break;
    case Status::kUpdated:
      break;
  }
  if (r.odometry_jump) {
    ROS_WARN_THROTTLE(5.0, "racecar_mcl: odometry jumped (reset?): motion not applied");
  }
  if (r.lost && !was_lost_) {
    ROS_WARN("racecar_mcl: lost (scan log-likelihood %.2f per beam, long-term %.2f): recovering",
             r.log_likelihood_fast, r.log_likelihood_slow);
  } else if (!r.lost && was_lost_ && r.status == Status::kUpdated) {
    ROS_INFO("racecar_mcl: found again");
  }
  if (r.status == Status::kUpdated) was_lost_ = r.lost;
  if (!outputs_.PublishUpdate(*core_, scan, out.mount, out.upside_down, result, out.update_ms, r)) {
    ++counters.nan_outputs;
    ROS_ERROR_THROTTLE(5.0, "racecar_mcl: non-finite estimate not published");
  }
  diagnostics_.RecordUpdate((ros::WallTime::now() - received).toSec() * 1e3, core_->filter().ess());
}

}  // namespace racecar_mcl::ros_bridge
