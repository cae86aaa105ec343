#include "racecar_mcl/ros/bag_replay.h"

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "racecar_mcl/core/map_loader.h"
#include "racecar_mcl/core/pose_buffer.h"
#include "racecar_mcl/ros/bag_io.h"
#include "racecar_mcl/ros/conversions.h"
#include "racecar_mcl/ros/scan_input.h"
#include "racecar_mcl/sim/pose_error.h"

namespace racecar_mcl::ros_bridge {
namespace {

Eigen::Matrix3d InitialCovariance(const RosSettings& ros) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int k = 0; k < 3; ++k) cov(k, k) = ros.initial_cov[k];
  return cov;
}

/// The replay's own messages, which Guarded() passes through unchanged.
class ReplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs `read`, a loop over the bag's messages. An exception from rosbag, tf2 or ros::Time
/// arithmetic (such as "Duration is out of dual 32-bit range") comes out as a ReplayError
/// naming the bag and what was being read, not as a bare library message.
template <class Read>
void Guarded(const std::string& bag, const std::string& reading, Read&& read) {
  try {
    read();
  } catch (const ReplayError&) {
    throw;
  } catch (const ReplayRefused&) {
    throw;
  } catch (const std::exception& e) {
    throw ReplayError("the bag " + bag + " could not be read (" + reading + "): " + e.what());
  }
}

/// Refused: none, or fewer than min_processed of the scans processed.
bool TooFew(const ReplayCounters& c, double min_processed) {
  return c.processed == 0 || static_cast<double>(c.processed) < min_processed * c.scans;
}

/// "2 of the 406 scans on /scan (0.5 %, below min_processed 0.95)": a refusal's figures.
std::string Shortfall(const ReplayCounters& c, const ReplayOptions& o) {
  char text[96];
  std::snprintf(text, sizeof(text), " (%.1f %%, below min_processed %g)",
                c.scans > 0 ? 100.0 * c.processed / c.scans : 0.0, o.min_processed);
  return std::to_string(c.processed) + " of the " + std::to_string(c.scans) + " scans on " +
         o.scan_topic + text;
}

}  // namespace

std::string DescribeDropped(const ReplayCounters& c) {
  std::string out = std::to_string(c.stamps_out_of_order) + " stamps out of order, " +
                    std::to_string(c.scans_rejected) + " rejected, " +
                    std::to_string(c.no_odometry) + " without odometry, " +
                    std::to_string(c.no_laser_transform) + " without a laser transform, " +
                    std::to_string(c.before_reference) + " before the reference began";
  if (c.zero_stamps > 0) out += " (" + std::to_string(c.zero_stamps) + " scans stamped 0)";
  return out;
}

std::vector<std::pair<double, core::Pose2>> ReadTum(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the TUM file " + path);
  std::vector<std::pair<double, core::Pose2>> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(fields >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) {
      throw std::runtime_error(path + ":" + std::to_string(number) +
                               ": expected 't x y z qx qy qz qw'");
    }
    out.emplace_back(t, core::Pose2{x, y, core::YawFromQuaternion(qx, qy, qz, qw)});
  }
  return out;
}

struct BagData {
  OdometryInput odometry;
  core::PoseBuffer reference;
  std::unique_ptr<tf2::BufferCore> tf;
};

BagReplay::BagReplay(const core::LocalizerOptions& core, const RosSettings& ros,
                     const ReplayOptions& options)
    : core_options_(core), ros_(ros), options_(options) {
  if (!(options_.min_processed >= 0.0 && options_.min_processed <= 1.0)) {
    throw std::invalid_argument("min_processed must be in [0, 1], got " +
                                std::to_string(options_.min_processed));
  }
  core_ = std::make_unique<core::LocalizerCore>(core_options_);  // validates the options
  // Before the map: a bag that cannot give a result costs no raycaster.
  rosbag::Bag bag = OpenBag(options_.bag, Topics());
  Guarded(options_.bag, "odometry, tf, reference and the scans' headers",
          [&] { ReadAndCheck(bag); });
  auto grid = std::make_shared<const core::OccupancyGrid>(core::LoadMap(ros_.map_file));
  if (!options_.interim) {
    const auto t0 = std::chrono::steady_clock::now();
    core_->SetMap(core::BuildMapBundle(grid, core_options_));
    swap_.full_build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return;
  }
  build_ = std::make_unique<core::BackgroundMapBuild>(grid, core_options_.map, core_options_.sensor,
                                                      core_options_.scan.max_range, true);
  core_->SetMap(build_->WaitAndTake());  // the interim bundle, or the full one
  const core::BackgroundMapBuild::Built first = build_->built().front();
  if (core_->map()->interim) {
    swap_.interim = first.method;
    swap_.interim_build_s = first.seconds;
  } else {
    swap_.full_build_s = build_->built().back().seconds;
  }
}

void BagReplay::TakeFinishedMap() {
  if (!build_) return;
  if (auto bundle = build_->Take()) {
    core_->SetMap(bundle);  // between two scans, as a new map
    swap_.full_build_s = build_->built().back().seconds;
  }
  if (build_->done() && !core_->map()->interim) build_.reset();
  if (core_->map()->interim) ++swap_.scans_on_interim;
}

BagReplay::~BagReplay() = default;

std::vector<std::string> BagReplay::Topics() const {
  std::vector<std::string> topics = {options_.scan_topic, "/tf", "/tf_static"};
  if (ros_.odom_source != OdomSource::kTf) topics.push_back(options_.odom_topic);
  if (!options_.reference.empty() && options_.reference[0] == '/') {
    topics.push_back(options_.reference);  // or a file
  }
  return topics;
}

void BagReplay::ReadAndCheck(rosbag::Bag& bag) {
  const std::string odom_frame = StripSlash(ros_.odom_frame);
  const std::string base_frame = StripSlash(ros_.base_frame);
  const bool odom_from_tf = ros_.odom_source == OdomSource::kTf;
  // A topic starts with '/'; so does an absolute path, which names an existing file.
  const bool reference_is_file =
      !options_.reference.empty() &&
      (options_.reference[0] != '/' || std::filesystem::is_regular_file(options_.reference));

  // --- Pass 1: odometry, tf, reference. ---------------------------------------------------
  core::PoseBuffer::Options all = core::OdometryBufferOptions();
  all.horizon = std::numeric_limits<double>::infinity();
  core::PoseBuffer::Options ref_options;
  ref_options.horizon = std::numeric_limits<double>::infinity();
  ref_options.max_gap = options_.reference_max_gap;
  data_.reset(new BagData{OdometryInput(all, OdometryInput::OnTimeJump::kNewEpoch),
                          core::PoseBuffer(ref_options), nullptr});
  OdometryInput& odometry = data_->odometry;
  core::PoseBuffer& reference = data_->reference;
  // The node's rules (OdometryInput); a message more than kTimeJumpBack older than the newest
  // begins a new epoch: what was read before stays for the scans before their own jump back.
  auto add_odometry = [&](const OdometryInput::Result& r) {
    using Outcome = OdometryInput::Outcome;
    ++counters_.odom_messages;
    counters_.odom_time_jumps += r.outcome == Outcome::kTimeJumpedBack;
    counters_.odom_rejected += r.outcome == Outcome::kRejected || r.outcome == Outcome::kOutOfOrder;
  };
  std::vector<std::pair<geometry_msgs::TransformStamped, bool>> transforms;  // and is_static
  std::vector<std::string> topics = {"/tf", "/tf_static"};
  if (!odom_from_tf) topics.push_back(options_.odom_topic);
  if (!options_.reference.empty() && !reference_is_file) topics.push_back(options_.reference);
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(topics))) {
    if (m.getTopic() == "/tf" || m.getTopic() == "/tf_static") {
      auto msg = m.instantiate<tf2_msgs::TFMessage>();
      if (!msg) continue;
      for (const auto& t : msg->transforms) {
        transforms.emplace_back(t, m.getTopic() == "/tf_static");
        if (odom_from_tf && StripSlash(t.header.frame_id) == odom_frame &&
            StripSlash(t.child_frame_id) == base_frame) {
          add_odometry(odometry.Add(t.header.stamp, t.transform));
        }
      }
    } else if (m.getTopic() == options_.odom_topic && !odom_from_tf) {
      auto msg = m.instantiate<nav_msgs::Odometry>();
      if (msg) {
        add_odometry(odometry.Add(msg->header.stamp, msg->pose.pose));
      } else {  // another type on the topic
        ++counters_.odom_messages;
        ++counters_.odom_rejected;
      }
    } else {
      double t;
      core::Pose2 p;
      if (PoseOf(m, &t, &p) && reference.Insert(t, p)) ++counters_.reference_poses;
    }
  }
  data_->tf = MakeTfBuffer(transforms);
  if (reference_is_file) {
    std::vector<std::pair<double, core::Pose2>> poses;
    try {
      poses = ReadTum(options_.reference);
    } catch (const std::runtime_error& e) {
      throw ReplayError(e.what());  // names the file and line, not the bag
    }
    for (const auto& [t, p] : poses) {
      if (reference.Insert(t, p)) ++counters_.reference_poses;
    }
  }
  if (!options_.reference.empty() && reference.empty()) {
    throw ReplayError("no reference poses in " + options_.reference +
                      (reference_is_file ? "" : "; the bag's topics: " + TopicsOf(bag)));
  }
  const bool explicit_start = options_.initial_pose || ros_.use_initial_pose || options_.global;
  if (!explicit_start && reference.empty()) {
    throw ReplayError("no way to start: give an initial pose, --global or a reference");
  }

  // --- The scans' headers against pass 1: the most pass 2 can process. ------------------
  // Pass 2's rules in its order: skipped before the start (the first scan with a reference,
  // unless the start is explicit), the time rule (ScanClock: a jump back resets the core's
  // time), dropped without odometry at the stamp, then the core drops a stamp not after the
  // last processed one since the last reset: the processed scans are, between two jumps, a
  // strictly increasing run of stamps among the others, at most the longest one (tails[k]: the
  // least last stamp of such a run of k + 1 scans).
  ReplayCounters& c = check_;
  std::vector<double> tails;
  long earlier_runs = 0;  // the longest runs before the last jump back
  ScanClock clock;
  std::string wrong_type;
  bool started = explicit_start;
  rosbag::View scans(bag, rosbag::TopicQuery(options_.scan_topic));
  for (const rosbag::MessageInstance& m : scans) {
    auto scan = m.instantiate<sensor_msgs::LaserScan>();
    if (!scan) {
      wrong_type = m.getDataType();
      break;
    }
    ++c.scans;
    c.zero_stamps += scan->header.stamp.isZero();
    const double stamp = scan->header.stamp.toSec();
    core::Pose2 unused;
    if (!started && reference.At(stamp, &unused) != core::PoseBuffer::Lookup::kOk) {
      ++c.before_reference;
      continue;
    }
    started = true;
    if (clock.Advance(scan->header.stamp) > 0.0) {
      ++c.time_jumps;
      earlier_runs += static_cast<long>(tails.size());
      tails.clear();
    }
    if (odometry.At(stamp, &unused, nullptr, clock.jumps()) != core::PoseBuffer::Lookup::kOk) {
      ++c.no_odometry;
      continue;
    }
    const auto at = std::lower_bound(tails.begin(), tails.end(), stamp);
    if (at == tails.end()) {
      tails.push_back(stamp);
    } else {
      *at = stamp;
    }
  }
  if (!wrong_type.empty()) {
    throw ReplayError(options_.scan_topic + " is not sensor_msgs/LaserScan but " + wrong_type);
  }
  if (c.scans == 0) {
    throw ReplayError("no messages on " + options_.scan_topic + " in " + options_.bag +
                      "; its topics: " + TopicsOf(bag));
  }
  c.processed = earlier_runs + static_cast<long>(tails.size());
  c.stamps_out_of_order = c.scans - c.before_reference - c.no_odometry - c.processed;
  if (!TooFew(c, options_.min_processed)) return;
  std::string why;
  if (odometry.empty()) {
    why = odom_from_tf ? "no odometry: no tf " + odom_frame + " -> " + base_frame + " in " +
                             options_.bag + " (set odom_source topic for an odometry topic); "
                       : "no odometry on " + options_.odom_topic + " in " + options_.bag +
                             "; its topics: " + TopicsOf(bag) + "; ";
  }
  throw ReplayRefused(why + "refused before loading the map: at most " + Shortfall(c, options_) +
                          " can be processed; dropped at least: " + DescribeDropped(c),
                      c, true);
}

void BagReplay::Run(const std::function<void(long, long)>& progress) {
  rosbag::Bag bag = OpenBag(options_.bag, {});  // checked by the constructor
  Guarded(options_.bag, "the scans on " + options_.scan_topic, [&] { Feed(bag, progress); });
  if (TooFew(counters_, options_.min_processed)) {
    throw ReplayRefused("refused: " + Shortfall(counters_, options_) +
                            " processed; dropped: " + DescribeDropped(counters_),
                        counters_, false);
  }
}

void BagReplay::Feed(rosbag::Bag& bag, const std::function<void(long, long)>& progress) {
  const core::PoseBuffer& reference = data_->reference;
  ScanSources sources;
  sources.transforms = LookupIn(*data_->tf);
  sources.fixed_mount = options_.laser_pose;
  sources.odometry = &data_->odometry;
  sources.odometry_path = options_.odom_path;
  // No clear_history: pass 1 kept the odometry between two jumps back in time as an epoch of its
  // own, and the scans after k jumps look theirs up in the k-th (what a live node would have
  // had then); tf holds the whole bag. The core's time is reset all the same.
  ScanPath path(ros_.base_frame, ros_.odom_frame, std::move(sources));

  // --- Pass 2: the scans. -----------------------------------------------------------------
  rosbag::View scans(bag, rosbag::TopicQuery(options_.scan_topic));
  const long total = static_cast<long>(scans.size());
  bool started = false;
  const auto wall_start = std::chrono::steady_clock::now();
  for (const rosbag::MessageInstance& m : scans) {
    auto scan = m.instantiate<sensor_msgs::LaserScan>();
    if (!scan) {
      throw ReplayError(options_.scan_topic + " is not sensor_msgs/LaserScan but " +
                        m.getDataType());
    }
    ++counters_.scans;
    counters_.zero_stamps += scan->header.stamp.isZero();
    if (progress && counters_.scans % 50 == 0) progress(counters_.scans, total);
    const double stamp = scan->header.stamp.toSec();
    core::Pose2 ref;
    const bool has_ref =
        !reference.empty() && reference.At(stamp, &ref) == core::PoseBuffer::Lookup::kOk;
    if (!started) {
      std::string why;
      if (options_.initial_pose || ros_.use_initial_pose) {
        const core::Pose2 p =
            options_.initial_pose
                ? *options_.initial_pose
                : core::Pose2{ros_.initial_pose[0], ros_.initial_pose[1], ros_.initial_pose[2]};
        if (!core_->SetInitialPose(p, InitialCovariance(ros_), &why)) {
          throw ReplayError("initial pose refused: " + why);
        }
      } else if (options_.global) {
        core_->SetGlobal();
      } else if (has_ref) {
        if (!core_->SetInitialPose(ref, InitialCovariance(ros_), &why)) {
          throw ReplayError("the first reference pose is refused as initial pose: " + why);
        }
      } else {
        // The constructor made sure there is a reference: it, hence the start, begins later.
        ++counters_.before_reference;
        continue;
      }
      started = true;
    }
    TakeFinishedMap();
    const ScanOutcome out = path.Process(*scan, core_.get());
    counters_.time_jumps += out.time_jump > 0.0;
    switch (out.status) {
      case ScanOutcome::Status::kProcessed:
        break;
      case ScanOutcome::Status::kNoFrameId:
      case ScanOutcome::Status::kNoLaserTransform:
      case ScanOutcome::Status::kBadLaserTransform:
        ++counters_.no_laser_transform;
        continue;
      case ScanOutcome::Status::kNoOdometryTransform:
      case ScanOutcome::Status::kNoOdometryYet:
      case ScanOutcome::Status::kOdometryAway:
        ++counters_.no_odometry;
        continue;
    }
    const core::UpdateResult& r = out.update;
    using Status = core::UpdateResult::Status;
    if (r.status == Status::kStampOutOfOrder) {
      ++counters_.stamps_out_of_order;
      continue;
    }
    if (r.status != Status::kUpdated && r.status != Status::kStationary &&
        r.status != Status::kCorrectionRejected) {
      ++counters_.scans_rejected;
      continue;
    }
    counters_.corrections += r.status == Status::kUpdated;
    ReplayRow row;
    row.stamp = stamp;
    row.estimate = core_->estimate().mean;
    row.odom = out.odom;
    row.has_reference = has_ref;
    row.reference = ref;
    row.ess = std::isfinite(r.ess) ? r.ess : core_->filter().ess();
    row.particles = static_cast<int>(core_->filter().size());
    row.update_ms = out.update_ms;
    row.agreement = core_->ScanAgreement(options_.agreement_tolerance);
    row.update = r;
    counters_.reference_missing += !has_ref && !reference.empty();
    rows_.push_back(row);
    ++counters_.processed;
  }
  counters_.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (progress) progress(counters_.scans, total);
}

std::vector<sim::ErrorSample> BagReplay::ErrorSamples() const {
  std::vector<sim::ErrorSample> out;
  out.reserve(rows_.size());
  for (const ReplayRow& r : rows_) {
    sim::ErrorSample s;
    s.t = r.stamp - rows_.front().stamp;
    s.update_ms = r.update_ms;
    if (r.has_reference) {
      const sim::PoseError e = sim::ComputePoseError(r.reference, r.estimate);
      s.err_xy = e.distance;
      s.err_theta = e.theta;
    } else {
      s.err_xy = s.err_theta = std::numeric_limits<double>::quiet_NaN();
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace racecar_mcl::ros_bridge
