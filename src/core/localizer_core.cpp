#include "racecar_mcl/core/localizer_core.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace racecar_mcl::core {

namespace {

// Purposes of the localizer's random streams (scan-matched draws).
constexpr uint64_t kGlobalDrawStream = 0x61b0, kInjectionStream = 0x7ec0;

bool NewFilterNeeded(const ParticleFilterOptions& a, const ParticleFilterOptions& b) {
  return a.particles != b.particles || a.seed != b.seed || a.threads != b.threads;
}

// The extra noise of a retried correction: fixed Gaussian noise, also for a zero step, of
// `scale` times RecoveryOptions::inflate_sigma_*.
std::shared_ptr<const MotionModel> InflationModel(const RecoveryOptions& o, double scale) {
  MotionModelOptions m;
  m.model = "gaussian_fixed";
  m.sigma_x = m.sigma_y = scale * o.inflate_sigma_xy;
  m.sigma_theta = scale * o.inflate_sigma_theta;
  m.noise_when_stationary = true;
  return MakeMotionModel(m);
}

}  // namespace

LocalizerCore::LocalizerCore(const LocalizerOptions& options)
    : options_((options.Validate(), options)),
      filter_(std::make_unique<ParticleFilter>(options.filter)),
      motion_(MakeMotionModel(options.motion)),
      inflate_(InflationModel(options.recovery, 1.0)),
      refine_(InflationModel(options.recovery, kRefineScale)),
      gate_(options.policy),
      resample_schedule_(options.policy),
      recovery_(options.recovery) {
  measurement_ = [this](const Eigen::Ref<const Eigen::Matrix3Xf>& particles, int64_t begin,
                        int64_t end,
                        double* out) { map_->sensor->Score(particles, begin, end, out); };
}

std::shared_ptr<const LocalizerCore::PreparedOptions> LocalizerCore::Prepare(
    const LocalizerOptions& options, const std::shared_ptr<const MapBundle>& map,
    ThreadPool* pool) {
  options.Validate();
  auto p = std::make_shared<PreparedOptions>();
  p->options = options;
  p->motion = MakeMotionModel(options.motion);
  if (map) {
    p->needs_new_raycaster =
        !RaycasterServes(*map, options.map, options.sensor, options.scan.max_range);
    // Until a new raycaster is built the old one serves, with the new sensor options.
    p->map = WithSensorModel(map, options.sensor, options.scan.max_range, pool);
  }
  return p;
}

bool LocalizerCore::SetOptions(const LocalizerOptions& options) {
  return Apply(*Prepare(options, map_));
}

bool LocalizerCore::Apply(const PreparedOptions& prepared) {
  const LocalizerOptions& options = prepared.options;
  if (NewFilterNeeded(options.filter, options_.filter)) {
    auto filter = std::make_unique<ParticleFilter>(options.filter);
    if (initialized_) {
      // The weighted covariance is positive semi-definite up to rounding: nudge it.
      filter->InitGaussian(estimate_.mean,
                           estimate_.covariance + 1e-9 * Eigen::Matrix3d::Identity());
    }
    filter_ = std::move(filter);
  } else {
    filter_->SetResamplingMethod(options.filter.resampling);
  }
  motion_ = prepared.motion;
  inflate_ = InflationModel(options.recovery, 1.0);
  refine_ = InflationModel(options.recovery, kRefineScale);
  options_ = options;
  gate_.SetOptions(options.policy);
  resample_schedule_.SetOptions(options.policy);
  recovery_.SetOptions(options.recovery);
  // The prepared bundle only if it is still the map in use (a new map may have come since).
  const bool current = prepared.map && map_ && prepared.map->grid == map_->grid &&
                       prepared.map->caster == map_->caster;
  if (current) {
    SetMap(prepared.map);
  } else if (map_) {
    SetMap(map_);  // a sensor model for the new options, built here
  }
  return prepared.needs_new_raycaster;
}

void LocalizerCore::SetMap(std::shared_ptr<const MapBundle> map) {
  if (!map || !map->grid || !map->caster || !map->sensor) return;
  const bool new_grid = !map_ || map_->grid != map->grid;
  map_ = WithSensorModel(map, options_.sensor, options_.scan.max_range);
  if (new_grid) sampler_.SetMap(*map_->grid);
  if (has_pending_pose_) {
    has_pending_pose_ = false;
    std::string why;
    SetInitialPose(pending_pose_, pending_cov_, &why);
  }
}

bool LocalizerCore::SetInitialPose(const Pose2& pose, const Eigen::Matrix3d& covariance,
                                   std::string* why) {
  auto reject = [&](const std::string& reason) {
    ++counters_.initial_poses_rejected;
    if (why) *why = reason;
    return false;
  };
  if (!pose.IsFinite()) return reject("initial pose has a NaN or infinite value");
  if (!covariance.allFinite()) return reject("initial covariance has a NaN or infinite value");
  for (int k = 0; k < 3; ++k) {
    if (covariance(k, k) < 0.0) return reject("initial covariance has a negative variance");
  }
  // Wider than this says nothing about where the robot is, and particles drawn from it could
  // leave float range (the eigen-decomposition also leaks some yaw variance into x and y).
  if (covariance(0, 0) > 1e12 || covariance(1, 1) > 1e12 || covariance(2, 2) > 1e4) {
    return reject("initial covariance is too wide (variance above 1e12 m^2 or 1e4 rad^2)");
  }
  if (std::abs(pose.x) > 1e6 || std::abs(pose.y) > 1e6) {
    return reject("initial pose is more than 1e6 m from the origin");
  }
  const Eigen::Matrix3d cov = 0.5 * (covariance + covariance.transpose());
  if (map_) {
    // Distance from the map's bounding box (its four corners in the world frame).
    const OccupancyGrid& g = *map_->grid;
    double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
    for (double gx : {0.0, static_cast<double>(g.width())}) {
      for (double gy : {0.0, static_cast<double>(g.height())}) {
        double wx, wy;
        g.GridToWorld(gx, gy, &wx, &wy);
        lo_x = std::min(lo_x, wx);
        hi_x = std::max(hi_x, wx);
        lo_y = std::min(lo_y, wy);
        hi_y = std::max(hi_y, wy);
      }
    }
    const double dx = std::max({lo_x - pose.x, 0.0, pose.x - hi_x});
    const double dy = std::max({lo_y - pose.y, 0.0, pose.y - hi_y});
    if (std::hypot(dx, dy) > options_.max_initial_pose_distance) {
      return reject("initial pose is " + std::to_string(std::hypot(dx, dy)) + " m outside the map");
    }
  }
  try {
    // Validates symmetry and positive semi-definiteness before touching any particle.
    ParticleFilterOptions probe = options_.filter;
    probe.particles = 1;
    probe.min_particles = probe.max_particles = 0;  // a fixed count: 1 may be below min_particles
    probe.threads = 1;
    ParticleFilter(probe).InitGaussian(pose, cov);
  } catch (const std::invalid_argument& e) {
    return reject(e.what());
  }
  if (!map_) {
    has_pending_pose_ = true;
    pending_pose_ = pose;
    pending_cov_ = cov;
    return true;
  }
  ApplyInitialPose(pose, cov);
  return true;
}

void LocalizerCore::ApplyInitialPose(const Pose2& pose, const Eigen::Matrix3d& cov) {
  filter_->InitGaussian(pose, cov);
  recovery_.Reset();
  global_proposal_pending_ = false;
  initialized_ = true;
  gate_.Reset();  // the first scan after a new pose is always folded in
  resample_schedule_.Reset();
  has_observation_ = false;
  has_odom_anchor_ = false;  // the pose holds "now": motion counts from the next scan on
  estimate_ = filter_->Estimate();
}

bool LocalizerCore::SetGlobal() {
  if (!map_) return false;
  filter_->InitUniform(*map_->grid);
  recovery_.StartGlobal();
  global_proposal_pending_ = options_.recovery.global_candidates > 0;
  initialized_ = true;
  gate_.Reset();
  resample_schedule_.Reset();
  has_observation_ = false;
  has_odom_anchor_ = false;
  estimate_ = filter_->Estimate();
  return true;
}

void LocalizerCore::ResetTime() {
  last_stamp_ = -1e300;
  has_odom_anchor_ = false;
}

UpdateResult LocalizerCore::ProcessScan(const ScanInput& input) {
  UpdateResult r;
  if (!Accept(input, &r)) return r;
  retry_possible_ = recovery_.MayRetry() && !global_proposal_pending_;
  if (retry_possible_) filter_->Save(&before_motion_);
  Predict(input, &r);
  if (!gate_.ShouldCorrect()) {
    ++counters_.stationary_skips;
    r.status = UpdateResult::Status::kStationary;
    Publish(input.odom_pose, false);
    return r;
  }
  gate_.Corrected();
  Observe(input, &r);
  if (global_proposal_pending_ && DrawGlobalCloud(&r)) {
    Publish(input.odom_pose, false);
    return r;
  }
  Correct(input.stamp, &r);
  Publish(input.odom_pose, r.status == UpdateResult::Status::kUpdated);
  return r;
}

bool LocalizerCore::Accept(const ScanInput& in, UpdateResult* r) {
  using Status = UpdateResult::Status;
  if (!map_) {
    ++counters_.scans_without_map;
    r->status = Status::kNoMap;
    return false;
  }
  if (!(in.stamp > last_stamp_)) {
    ++counters_.stamps_out_of_order;
    r->status = Status::kStampOutOfOrder;
    return false;
  }
  const Pose2& odom = in.odom_pose;
  if (!odom.IsFinite() || std::abs(odom.x) > kMaxOdometry || std::abs(odom.y) > kMaxOdometry ||
      !std::isfinite(in.mount.x) || !std::isfinite(in.mount.y) || !std::isfinite(in.mount.yaw)) {
    ++counters_.odometry_rejected;
    r->status = Status::kBadOdometry;
    r->message = "odometry or laser pose is not finite (or odometry is beyond 1e9 m)";
    return false;
  }
  if (!PrepareScan(in.scan, options_.scan, &prepared_, &r->message)) {
    ++counters_.scans_rejected;
    r->status = Status::kScanRejected;
    return false;
  }
  counters_.beams_dropped += prepared_.counts.dropped();
  if (!initialized_) {
    ++counters_.scans_without_initial_pose;
    r->status = Status::kNoInitialPose;
    return false;
  }
  return true;
}

namespace {
double Norm(const Pose2& d) { return std::hypot(d.x, d.y); }
}  // namespace

void LocalizerCore::Predict(const ScanInput& in, UpdateResult* r) {
  has_step_ = false;
  if (!has_odom_anchor_) last_speed_ = NAN;
  if (has_odom_anchor_) {
    size_t skipped = 0;
    const OdometryMotion m =
        IntegrateOdometry({last_stamp_, last_odom_}, in.odom_path, in.odom_path_size,
                          {in.stamp, in.odom_pose}, options_.jump_limits(), &skipped);
    counters_.odometry_rejected += skipped;
    if (m.jumps > 0) {
      ++counters_.odometry_jumps;
      r->odometry_jump = true;
    }
    if (m.steps > 0) {  // else the one step was a jump: nothing moves
      MotionStep step;
      step.delta = m.delta;
      step.dt = in.stamp - last_stamp_;
      step.path_length = m.length;
      step.path_turn = m.turn;
      // The odometry's acceleration from the previous step's speed to this one's.
      const double speed = step.dt > 0.0 ? std::max(m.length, Norm(m.delta)) / step.dt : NAN;
      if (std::isfinite(last_speed_) && std::isfinite(speed)) {
        step.accel = (speed - last_speed_) / step.dt;
      }
      last_speed_ = speed;
      filter_->Predict(*motion_, step);
      gate_.AddMotion(step.delta);
      step_ = step;
      has_step_ = true;
    }
  }
  last_odom_ = in.odom_pose;
  has_odom_anchor_ = true;
  last_stamp_ = in.stamp;
}

bool LocalizerCore::Deskew(const ScanInput& in) {
  const DeskewMode mode = options_.scan.deskew;
  if (mode == DeskewMode::kOff) return false;
  if (!prepared_.timed) {
    counters_.scans_not_deskewed +=
        mode == DeskewMode::kOn || (in.scan.time_increment != 0.0f);  // a garbage one
    return false;
  }
  if (!sweep_.Set(in.sweep_odom, in.sweep_odom_size, in.stamp)) {
    ++counters_.scans_not_deskewed;
    return false;
  }
  DeskewBeams(sweep_, in.mount, static_cast<float>(options_.scan.max_range), prepared_.times,
              &prepared_.angles, &prepared_.ranges);
  ++counters_.scans_deskewed;
  return true;
}

void LocalizerCore::Observe(const ScanInput& in, UpdateResult* r) {
  if (in.upside_down) {
    for (float& a : prepared_.angles) a = -a;
  }
  r->deskewed = Deskew(in);
  Observation& o = observation_;
  o.beams.Assign(prepared_.angles.data(), prepared_.angles.size());
  o.ranges.assign(prepared_.ranges.begin(), prepared_.ranges.end());  // no allocation once grown
  o.mount = in.mount;
  o.max_range = static_cast<float>(options_.scan.max_range);
  map_->sensor->SetObservation(o);
  has_observation_ = true;
}

bool LocalizerCore::DrawGlobalCloud(UpdateResult* r) {
  // A global initialisation: draw the cloud from free-space poses kept by how well they
  // explain this scan (recovery's proposal with the whole cloud), which represents the
  // posterior after the first scan far better than a uniform cloud weighted by it. This scan
  // is then accounted for: no correction with it.
  global_proposal_pending_ = false;
  Rng rng = Rng::ForStream(options_.filter.seed, kGlobalDrawStream, ++draws_);
  if (!sampler_.SamplePrefiltered(filter_->size(), options_.recovery.global_candidates,
                                  *map_->sensor, observation_, options_.recovery.global_prefilter,
                                  filter_->pool(), rng)) {
    return false;
  }
  filter_->Replace(sampler_.poses());
  r->status = UpdateResult::Status::kUpdated;
  ++counters_.updates;
  return true;
}

void LocalizerCore::Correct(double stamp, UpdateResult* r) {
  map_->sensor->BeginCorrection(filter_->particles(), filter_->pool());
  if (!filter_->Correct(measurement_)) {
    ++counters_.corrections_rejected;
    r->status = UpdateResult::Status::kCorrectionRejected;
    return;
  }
  r->status = UpdateResult::Status::kUpdated;
  double ell = map_->sensor->NatsPerBeam(filter_->last_log_marginal(), observation_.size());
  if (retry_possible_ && recovery_.ShouldRetry(ell)) ell = RetryWithWiderNoise(ell, r);
  r->ess = filter_->ess();
  // The estimate of the corrected weights, before resampling adds its noise and recovery its
  // injected particles (weighted only by the next scan).
  estimate_ = filter_->Estimate();
  const RecoveryDecision d = recovery_.AfterCorrection(ell, stamp);
  counters_.lost_events += d.became_lost;
  r->log_likelihood = ell;
  r->log_likelihood_fast = d.fast;
  r->log_likelihood_slow = d.slow;
  r->lost = d.lost;
  if (d.inject_fraction > 0.0) {
    r->injected = Inject(d.inject_fraction);
    r->resampled = true;
    counters_.injected_particles += r->injected;
  } else if (resample_schedule_.AfterCorrection(filter_->ess(), filter_->size())) {
    filter_->Resample();
    r->resampled = true;
  }
  ++counters_.updates;
}

double LocalizerCore::RetryWithWiderNoise(double nats_per_beam, UpdateResult* r) {
  ++counters_.retries;
  r->retried = 1;
  const double retried = CorrectIfBetter(nats_per_beam, [this] {
    filter_->Restore(before_motion_);
    if (has_step_) filter_->Predict(*motion_, step_);
    filter_->Predict(*inflate_, MotionStep{});
  });
  if (!(retried > nats_per_beam)) return nats_per_beam;
  ++counters_.retries_kept;
  r->retried = 2;
  // The retry spread the cloud over inflate_sigma_*; the few particles that explain the scan
  // then carry nearly all the weight, each with the retry's position error (up to a few
  // decimetres on the CARMEN Seattle log). A second, narrower stage around them, with the same
  // scan: kept only when the refined cloud explains it better still.
  const double refined = CorrectIfBetter(retried, [this] {
    filter_->Resample();
    filter_->Predict(*refine_, MotionStep{});
  });
  counters_.retries_refined += refined > retried;
  return refined;
}

double LocalizerCore::CorrectIfBetter(double nats_per_beam, const std::function<void()>& stage) {
  filter_->Save(&corrected_);
  stage();
  if (filter_->Correct(measurement_)) {
    const double corrected =
        map_->sensor->NatsPerBeam(filter_->last_log_marginal(), observation_.size());
    if (corrected > nats_per_beam) return corrected;
  }
  filter_->Restore(corrected_);
  return nats_per_beam;
}

int LocalizerCore::Inject(double fraction) {
  Rng rng = Rng::ForStream(options_.filter.seed, kInjectionStream, ++draws_);
  const int64_t k =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(fraction * filter_->size())));
  if (!sampler_.Sample(k, options_.recovery.candidates_per_particle, *map_->sensor, filter_->pool(),
                       rng)) {
    filter_->Resample();
    return 0;
  }
  const Eigen::Ref<const Eigen::Matrix3Xf> injected(sampler_.poses());
  filter_->Resample(&injected, -options_.recovery.inject_penalty);
  return static_cast<int>(k);
}

void LocalizerCore::Publish(const Pose2& odom_pose, bool estimated) {
  if (!estimated) estimate_ = filter_->Estimate();
  map_to_odom_ = Compose(estimate_.mean, Inverse(odom_pose));
}

double LocalizerCore::ScanAgreement(float tolerance) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!map_ || !has_observation_ || observation_.size() == 0) return nan;
  double x, y, heading;
  SensorPose(estimate_.mean.x, estimate_.mean.y, estimate_.mean.theta, observation_.mount, &x, &y,
             &heading);
  Eigen::Matrix<float, 3, 1> pose;
  pose << static_cast<float>(x), static_cast<float>(y), static_cast<float>(WrapAngle(heading));
  agreement_ranges_.resize(observation_.size(), 1);
  map_->caster->Cast(pose, observation_.beams, agreement_ranges_);
  int used = 0, agree = 0;
  for (int b = 0; b < observation_.size(); ++b) {
    const float z = observation_.ranges[b];
    if (!(z < observation_.max_range)) continue;
    ++used;
    agree += std::abs(z - agreement_ranges_(b, 0)) <= tolerance;
  }
  return used > 0 ? static_cast<double>(agree) / used : nan;
}

}  // namespace racecar_mcl::core
