#include "racecar_mcl/core/localizer_core.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "racecar_mcl/core/lut.h"

namespace racecar_mcl {

namespace {

RaycasterOptions CasterOptions(const LocalizerOptions& o) {
  RaycasterOptions r = o.raycaster;
  r.max_range = o.beam.max_range;
  return r;
}

bool SameCaster(const LocalizerOptions& a, const LocalizerOptions& b) {
  const RaycasterOptions ra = CasterOptions(a), rb = CasterOptions(b);
  return a.raycaster_method == b.raycaster_method && ra.max_range == rb.max_range &&
         ra.unknown == rb.unknown && ra.theta_bins == rb.theta_bins &&
         ra.lut_max_memory_mb == rb.lut_max_memory_mb;
}

}  // namespace

void RecoveryOptions::Validate() const {
  if (!(alpha_slow > 0.0 && alpha_slow < 1.0)) {
    throw std::invalid_argument("recovery alpha_slow must be in (0, 1), got " +
                                std::to_string(alpha_slow));
  }
  if (!(alpha_fast > alpha_slow && alpha_fast <= 1.0)) {
    throw std::invalid_argument("recovery alpha_fast must be in (alpha_slow, 1], got " +
                                std::to_string(alpha_fast));
  }
  if (!(lost_drop > 0.0) || !std::isfinite(lost_drop)) {
    throw std::invalid_argument("recovery lost_drop must be finite and > 0, got " +
                                std::to_string(lost_drop));
  }
  if (!(inject_fraction > 0.0 && inject_fraction <= 1.0)) {
    throw std::invalid_argument("recovery inject_fraction must be in (0, 1], got " +
                                std::to_string(inject_fraction));
  }
  if (candidates_per_particle < 1 || candidates_per_particle > 1000) {
    throw std::invalid_argument("recovery candidates_per_particle must be in [1, 1000], got " +
                                std::to_string(candidates_per_particle));
  }
  if (lost_after < 1 || lost_after > 10000) {
    throw std::invalid_argument("recovery lost_after must be in [1, 10000], got " +
                                std::to_string(lost_after));
  }
  if (global_candidates < 0 || global_candidates > 1000) {
    throw std::invalid_argument("recovery global_candidates must be in [0, 1000], got " +
                                std::to_string(global_candidates));
  }
}

void LocalizerOptions::Validate() const {
  recovery.Validate();
  filter.Validate();
  motion.Validate();
  beam.Validate();
  scan.Validate();
  CasterOptions(*this).Validate();
  const auto& methods = RaycasterMethods();
  if (std::find(methods.begin(), methods.end(), raycaster_method) == methods.end()) {
    throw std::invalid_argument("localizer raycaster_method '" + raycaster_method +
                                "' is not one of bresenham, ray_marching, cddt, pcddt, lut");
  }
  if (!(std::isfinite(max_odom_jump) && max_odom_jump > 0.0)) {
    throw std::invalid_argument("localizer max_odom_jump must be finite and > 0 [m]");
  }
  if (!(std::isfinite(max_odom_jump_angle) && max_odom_jump_angle > 0.0)) {
    throw std::invalid_argument("localizer max_odom_jump_angle must be finite and > 0 [rad]");
  }
  if (!(std::isfinite(update_min_distance) && update_min_distance >= 0.0)) {
    throw std::invalid_argument("localizer update_min_distance must be finite and >= 0 [m]");
  }
  if (!(std::isfinite(update_min_angle) && update_min_angle >= 0.0)) {
    throw std::invalid_argument("localizer update_min_angle must be finite and >= 0 [rad]");
  }
  if (!(std::isfinite(max_initial_pose_distance) && max_initial_pose_distance >= 0.0)) {
    throw std::invalid_argument("localizer max_initial_pose_distance must be finite and >= 0");
  }
}

std::shared_ptr<const MapBundle> BuildMapBundle(std::shared_ptr<const OccupancyGrid> grid,
                                                const LocalizerOptions& options, ThreadPool* pool) {
  options.Validate();
  auto bundle = std::make_shared<MapBundle>();
  bundle->grid = grid;
  const RaycasterOptions ro = CasterOptions(options);
  std::string method = options.raycaster_method;
  if (method == "lut") {
    const double mb = LutRaycaster::TableBytes(*grid, ro) / (1024.0 * 1024.0);
    if (mb > ro.lut_max_memory_mb) {
      std::ostringstream note;
      note << "lut would need " << mb << " MiB > lut_max_memory_mb " << ro.lut_max_memory_mb
           << ": using pcddt";
      bundle->note = note.str();
      method = "pcddt";
    }
  }
  bundle->caster = MakeRaycaster(method, grid, ro, pool);
  return bundle;
}

LocalizerCore::LocalizerCore(const LocalizerOptions& options)
    : options_((options.Validate(), options)),
      filter_(std::make_unique<ParticleFilter>(options.filter)),
      motion_(std::make_shared<const MotionModel>(options.motion)),
      beam_(std::make_shared<const BeamModel>(options.beam)) {
  measurement_ = [this](const Eigen::Ref<const Eigen::Matrix3Xf>& particles, int64_t begin,
                        int64_t end, double* out) {
    map_->caster->Score(particles, mount_, beams_, beam_->score_table(), rows_.data(), begin, end,
                        out);
  };
}

std::shared_ptr<const LocalizerCore::PreparedOptions> LocalizerCore::Prepare(
    const LocalizerOptions& options) {
  options.Validate();
  auto p = std::make_shared<PreparedOptions>();
  p->options = options;
  p->motion = std::make_shared<const MotionModel>(options.motion);
  p->beam = std::make_shared<const BeamModel>(options.beam);
  return p;
}

bool LocalizerCore::SetOptions(const LocalizerOptions& options) { return Apply(*Prepare(options)); }

bool LocalizerCore::Apply(const PreparedOptions& prepared) {
  const LocalizerOptions& options = prepared.options;
  const bool rebuild = !SameCaster(options_, options);
  const bool new_filter = options.filter.particles != options_.filter.particles ||
                          options.filter.seed != options_.filter.seed ||
                          options.filter.threads != options_.filter.threads;
  if (new_filter) {
    auto filter = std::make_unique<ParticleFilter>(options.filter);
    if (initialized_) {
      // The weighted covariance is positive semi-definite up to rounding: nudge it.
      filter->InitGaussian(estimate_.mean,
                           estimate_.covariance + 1e-9 * Eigen::Matrix3d::Identity());
    }
    filter_ = std::move(filter);
  } else {
    filter_->SetResampling(options.filter.resampling, options.filter.resample_threshold);
  }
  motion_ = prepared.motion;
  beam_ = prepared.beam;
  options_ = options;
  return rebuild;
}

void LocalizerCore::SetMap(std::shared_ptr<const MapBundle> map) {
  if (!map || !map->grid || !map->caster) return;
  map_ = std::move(map);
  free_cells_ = map_->grid->Indices(CellState::kFree);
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
  ResetLikelihoodAverages();
  global_proposal_pending_ = false;
  global_phase_ = false;
  initialized_ = true;
  corrected_since_init_ = false;  // the first scan after a new pose is always folded in
  has_odom_anchor_ = false;       // the pose holds "now": motion counts from the next scan on
  estimate_ = filter_->Estimate();
}

bool LocalizerCore::SetGlobal() {
  if (!map_) return false;
  filter_->InitUniform(*map_->grid);
  ResetLikelihoodAverages();
  global_proposal_pending_ = options_.recovery.global_candidates > 0;
  global_phase_ = true;
  global_start_ = std::numeric_limits<double>::quiet_NaN();
  initialized_ = true;
  corrected_since_init_ = false;
  has_odom_anchor_ = false;
  estimate_ = filter_->Estimate();
  return true;
}

void LocalizerCore::ResetLikelihoodAverages() {
  has_averages_ = false;
  lost_ = false;
  below_ = 0;
}

bool LocalizerCore::SampleFromScan(int64_t k, int candidates_per_pose, Rng& rng) {
  if (free_cells_.empty() || k < 1) return false;
  const int64_t c = k * candidates_per_pose;
  // Candidates uniform over the free space, headings uniform.
  candidates_.resize(3, c);
  const OccupancyGrid& grid = *map_->grid;
  for (int64_t i = 0; i < c; ++i) {
    const int64_t cell =
        free_cells_[static_cast<size_t>(rng.Uniform() * free_cells_.size()) % free_cells_.size()];
    double wx, wy;
    grid.GridToWorld(static_cast<double>(cell % grid.width()) + rng.Uniform(),
                     static_cast<double>(cell / grid.width()) + rng.Uniform(), &wx, &wy);
    candidates_.col(i) << static_cast<float>(wx), static_cast<float>(wy),
        static_cast<float>(rng.Uniform(-kPi, kPi));
  }
  // Kept in proportion to how well their scans match the map (the correction's model).
  candidate_loglik_.resize(c);
  filter_->pool().ParallelFor(c, [&](int64_t begin, int64_t end, int) {
    measurement_(candidates_, begin, end, candidate_loglik_.data() + begin);
  });
  if (!NormalizeLogWeights(candidate_loglik_, candidate_weights_)) return false;
  candidate_indices_.resize(k);  // k systematic draws among the c candidates
  racecar_mcl::Resample(ResamplingMethod::kSystematic, candidate_weights_, rng,
                        candidate_cumulative_, candidate_indices_);
  picked_.resize(3, k);
  for (int64_t j = 0; j < k; ++j) picked_.col(j) = candidates_.col(candidate_indices_[j]);
  return true;
}

int LocalizerCore::Recover(Rng& rng, double fraction) {
  const RecoveryOptions& ro = options_.recovery;
  const int64_t k =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(fraction * filter_->size())));
  if (!SampleFromScan(k, ro.candidates_per_particle, rng)) {
    filter_->Resample();
    return 0;
  }
  const Eigen::Ref<const Eigen::Matrix3Xf> injected(picked_);
  filter_->Resample(&injected);
  return static_cast<int>(k);
}

void LocalizerCore::ResetTime() {
  last_stamp_ = -1e300;
  has_odom_anchor_ = false;
}

UpdateResult LocalizerCore::ProcessScan(const ScanView& scan, const SensorOffset& mount,
                                        bool upside_down, const Pose2& odom_pose, double stamp) {
  UpdateResult r;
  using Status = UpdateResult::Status;
  if (!map_) {
    ++counters_.scans_without_map;
    r.status = Status::kNoMap;
    return r;
  }
  if (!(stamp > last_stamp_)) {
    ++counters_.stamps_out_of_order;
    r.status = Status::kStampOutOfOrder;
    return r;
  }
  // Odometry farther out than kMaxOdometry is garbage, and would overflow map -> odom (its
  // inverse composed with the estimate) or the increment between two poses to inf or NaN.
  constexpr double kMaxOdometry = 1e9;  // [m]
  if (!odom_pose.IsFinite() || std::abs(odom_pose.x) > kMaxOdometry ||
      std::abs(odom_pose.y) > kMaxOdometry || !std::isfinite(mount.x) || !std::isfinite(mount.y) ||
      !std::isfinite(mount.yaw)) {
    ++counters_.odometry_rejected;
    r.status = Status::kBadOdometry;
    r.message = "odometry or laser pose is not finite (or odometry is beyond 1e9 m)";
    return r;
  }
  if (!PrepareScan(scan, options_.scan, static_cast<float>(options_.beam.max_range), &prepared_,
                   &r.message)) {
    ++counters_.scans_rejected;
    r.status = Status::kScanRejected;
    return r;
  }
  counters_.beams_dropped += prepared_.counts.dropped();
  if (!initialized_) {
    ++counters_.scans_without_initial_pose;
    r.status = Status::kNoInitialPose;
    return r;
  }
  if (has_odom_anchor_) {
    const Pose2 delta = OdometryIncrement(last_odom_, odom_pose);
    if (std::hypot(delta.x, delta.y) > options_.max_odom_jump ||
        std::abs(delta.theta) > options_.max_odom_jump_angle) {
      ++counters_.odometry_jumps;
      r.odometry_jump = true;
    } else {
      filter_->Predict(*motion_, delta);
      moved_since_correction_ += std::hypot(delta.x, delta.y);
      turned_since_correction_ += std::abs(delta.theta);
    }
  }
  last_odom_ = odom_pose;
  has_odom_anchor_ = true;
  last_stamp_ = stamp;

  const bool moved = moved_since_correction_ >= options_.update_min_distance ||
                     turned_since_correction_ >= options_.update_min_angle;
  if (corrected_since_init_ && !moved) {
    ++counters_.stationary_skips;
    r.status = Status::kStationary;
    estimate_ = filter_->Estimate();
    map_to_odom_ = Compose(estimate_.mean, Inverse(odom_pose));
    return r;
  }
  moved_since_correction_ = turned_since_correction_ = 0.0;
  corrected_since_init_ = true;
  if (upside_down) {
    for (float& a : prepared_.angles) a = -a;
  }
  beams_.Assign(prepared_.angles.data(), prepared_.angles.size());
  corrected_ranges_.assign(prepared_.ranges.begin(),
                           prepared_.ranges.end());  // no allocation once grown
  beam_->ObservedRows(prepared_.ranges, &rows_);
  mount_ = mount;
  if (global_proposal_pending_) {
    // A global initialisation: draw the cloud from free-space poses kept by how well they
    // explain this scan (recovery's proposal with the whole cloud), which represents the
    // posterior after the first scan far better than a uniform cloud weighted by it. This
    // scan is then accounted for: no correction with it.
    global_proposal_pending_ = false;
    Rng rng = Rng::ForStream(options_.filter.seed, 0x61b0, ++recoveries_);
    if (SampleFromScan(filter_->size(), options_.recovery.global_candidates, rng)) {
      filter_->Replace(picked_);
      r.status = Status::kUpdated;
      ++counters_.updates;
      estimate_ = filter_->Estimate();
      map_to_odom_ = Compose(estimate_.mean, Inverse(odom_pose));
      return r;
    }
  }
  bool estimated_before_resampling = false;
  if (filter_->Correct(measurement_)) {
    r.status = Status::kUpdated;
    r.ess = filter_->ess();
    // The estimate of the corrected weights, before resampling adds its noise and recovery its
    // injected particles (weighted only by the next scan).
    estimate_ = filter_->Estimate();
    estimated_before_resampling = true;
    // Per-beam log-likelihood, squash undone (the beam count and squash then do not matter).
    const double ell =
        filter_->last_log_marginal() * options_.beam.squash / std::max<int>(1, beams_.size());
    const RecoveryOptions& ro = options_.recovery;
    if (!has_averages_) {
      ell_fast_ = ell_slow_ = ell;
      has_averages_ = true;
    } else {
      ell_fast_ += ro.alpha_fast * (ell - ell_fast_);
      ell_slow_ += ro.alpha_slow * (ell - ell_slow_);
    }
    const bool was_lost = lost_;
    // Lost once the drop has lasted lost_after corrections: a brief dip (a corner the map
    // draws a little differently) is not a kidnapping.
    below_ = ell_fast_ < ell_slow_ - ro.lost_drop ? below_ + 1 : 0;
    lost_ = below_ >= ro.lost_after;
    counters_.lost_events += lost_ && !was_lost;
    r.log_likelihood = ell;
    r.log_likelihood_fast = ell_fast_;
    r.log_likelihood_slow = ell_slow_;
    r.lost = lost_;
    // While lost, and for a while after a global initialisation (where a wrong place can
    // explain the first scans as well as the right one), part of the cloud is redrawn from
    // scan-matched free-space poses.
    if (global_phase_) {
      // (Re)started at the first correction, and when time went back (a bag on loop).
      if (!(stamp >= global_start_)) global_start_ = stamp;
      global_phase_ = stamp - global_start_ < kGlobalPhase;
    }
    if ((lost_ || global_phase_) && ro.enabled) {
      Rng rng = Rng::ForStream(options_.filter.seed, 0x7ec0, ++recoveries_);
      r.injected = Recover(rng, lost_ ? ro.inject_fraction : kGlobalPhaseFraction);
      r.resampled = true;
      counters_.injected_particles += r.injected;
    } else {
      r.resampled = filter_->ResampleIfNeeded();
    }
    ++counters_.updates;
  } else {
    ++counters_.corrections_rejected;
    r.status = Status::kCorrectionRejected;
  }
  if (!estimated_before_resampling) estimate_ = filter_->Estimate();
  map_to_odom_ = Compose(estimate_.mean, Inverse(odom_pose));
  return r;
}

double LocalizerCore::ScanAgreement(float tolerance) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!map_ || !corrected_since_init_ || beams_.size() == 0) return nan;
  const Pose2 laser = Compose(estimate_.mean, Pose2{mount_.x, mount_.y, mount_.yaw});
  Eigen::Matrix<float, 3, 1> pose;
  pose << static_cast<float>(laser.x), static_cast<float>(laser.y), static_cast<float>(laser.theta);
  agreement_ranges_.resize(beams_.size(), 1);
  map_->caster->Cast(pose, beams_, agreement_ranges_);
  const float max_range = static_cast<float>(options_.beam.max_range);
  int used = 0, agree = 0;
  for (int b = 0; b < beams_.size(); ++b) {
    const float z = corrected_ranges_[b];
    if (!(z < max_range)) continue;
    ++used;
    agree += std::abs(z - agreement_ranges_(b, 0)) <= tolerance;
  }
  return used > 0 ? static_cast<double>(agree) / used : nan;
}

}  // namespace racecar_mcl
