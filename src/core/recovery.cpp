#include "racecar_mcl/core/recovery.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "racecar_mcl/core/estimation.h"
#include "racecar_mcl/core/resampling.h"

namespace racecar_mcl::core {

const ParamTable<RecoveryOptions>& RecoveryParams() {
  using O = RecoveryOptions;
  static const ParamTable<O> table(
      "Recovery",
      {param::Flag("recovery", &O::enabled,
                   "inject scan-matched particles while lost and after a global start"),
       param::Number("recovery_alpha_slow", &O::alpha_slow, BelowFrom(0.0, 1.0), "",
                     "long-term average's rate per correction; 0 (or recovery_alpha_fast 0): "
                     "recovery off, as in amcl"),
       param::Number("recovery_alpha_fast", &O::alpha_fast, Between(0.0, 1.0), "",
                     "short-term average's rate (> recovery_alpha_slow)"),
       param::Number("recovery_lost_drop", &O::lost_drop, Above(0.0), "nats/beam",
                     "lost when the short-term average falls this far below the long-term one"),
       param::Integer("recovery_lost_after", &O::lost_after, Between(1, 10000), "",
                      "corrections the drop must last"),
       param::Number("recovery_inject_fraction", &O::inject_fraction, AboveUpTo(0.0, 1.0), "",
                     "share of the particles replaced per correction while lost"),
       param::Integer("recovery_candidates", &O::candidates_per_particle, Between(1, 1000), "",
                      "free-space candidates scored per injected particle"),
       param::Number("recovery_inject_penalty", &O::inject_penalty, AtLeast(0.0), "nats",
                     "an injected particle's log-weight below the cloud's: it must explain the "
                     "next scans this much better to take over"),
       param::Integer("global_candidates", &O::global_candidates, Between(0, 1000), "",
                      "a global start's cloud is drawn from this many scan-scored candidates "
                      "per particle at the first scan; 0: a plain uniform cloud"),
       param::Number("global_prefilter", &O::global_prefilter, AboveUpTo(0.0, 1.0), "",
                     "fraction of a global start's candidates, the best by a coarse distance "
                     "field of their beam end points, scored by the sensor model; 1: all"),
       param::Number("global_inject_duration", &O::global_inject_duration, AtLeast(0.0), "s",
                     "after a global start, this much scan time with global_inject_fraction "
                     "of the cloud redrawn from scan-matched poses per correction (0: none)"),
       param::Number("global_inject_fraction", &O::global_inject_fraction, AboveUpTo(0.0, 1.0), "",
                     "share of the particles redrawn per correction in that time"),
       param::Number("inflate_drop", &O::inflate_drop, AtLeast(0.0), "nats/beam",
                     "a correction this far below the long-term average is retried with wider "
                     "motion noise, kept if it explains the scan better (0: off)"),
       param::Number("inflate_sigma_xy", &O::inflate_sigma_xy, AtLeast(0.0), "m",
                     "the retry's extra position noise"),
       param::Number("inflate_sigma_theta", &O::inflate_sigma_theta, AtLeast(0.0), "rad",
                     "the retry's extra heading noise")});
  return table;
}

void RecoveryOptions::Validate() const {
  CheckOptions(RecoveryParams(), *this);
  if (alpha_slow > 0.0 && alpha_fast > 0.0 && !(alpha_fast > alpha_slow)) {
    throw std::invalid_argument(
        "parameter recovery_alpha_fast must be > recovery_alpha_slow, got " +
        std::to_string(alpha_fast) + " <= " + std::to_string(alpha_slow));
  }
}

void RecoveryPolicy::Reset() {
  has_averages_ = false;
  lost_ = false;
  below_ = 0;
  global_phase_ = false;
}

void RecoveryPolicy::StartGlobal() {
  Reset();
  global_phase_ = true;
  global_start_ = std::numeric_limits<double>::quiet_NaN();
}

RecoveryDecision RecoveryPolicy::AfterCorrection(double nats_per_beam, double stamp) {
  const RecoveryOptions& ro = options_;
  if (!has_averages_) {
    fast_ = slow_ = nats_per_beam;
    has_averages_ = true;
  } else {
    fast_ += ro.alpha_fast * (nats_per_beam - fast_);
    slow_ += ro.alpha_slow * (nats_per_beam - slow_);
  }
  const bool was_lost = lost_;
  // Lost once the drop has lasted lost_after corrections: a brief dip (a corner the map draws a
  // little differently) is not a kidnapping.
  below_ = fast_ < slow_ - ro.lost_drop ? below_ + 1 : 0;
  lost_ = below_ >= ro.lost_after;
  if (global_phase_) {
    // (Re)started at the first correction, and when time went back (a bag on loop).
    if (!(stamp >= global_start_)) global_start_ = stamp;
    global_phase_ = stamp - global_start_ < ro.global_inject_duration;
  }
  RecoveryDecision d;
  d.fast = fast_;
  d.slow = slow_;
  d.lost = lost_;
  d.became_lost = lost_ && !was_lost;
  if ((lost_ || global_phase_) && ro.active()) {
    d.inject_fraction = lost_ ? ro.inject_fraction : ro.global_inject_fraction;
  }
  return d;
}

void ScanMatchedSampler::SetMap(const OccupancyGrid& grid) {
  grid_ = &grid;
  free_cells_ = grid.Indices(CellState::kFree);
  coarse_.reset();  // built again for this map at its first use
}

bool ScanMatchedSampler::Sample(int64_t k, int candidates_per_pose, const SensorModel& model,
                                ThreadPool& pool, Rng& rng) {
  if (grid_ == nullptr || free_cells_.empty() || k < 1) return false;
  const int64_t c = k * candidates_per_pose;
  DrawCandidates(c, rng);
  return ScoreAndDraw(k, c, model, pool, rng);
}

void ScanMatchedSampler::DrawCandidates(int64_t c, Rng& rng) {
  // Candidates uniform over the free space, headings uniform.
  candidates_.resize(3, c);
  const OccupancyGrid& grid = *grid_;
  for (int64_t i = 0; i < c; ++i) {
    const int64_t cell =
        free_cells_[static_cast<size_t>(rng.Uniform() * free_cells_.size()) % free_cells_.size()];
    double wx, wy;
    grid.GridToWorld(static_cast<double>(cell % grid.width()) + rng.Uniform(),
                     static_cast<double>(cell / grid.width()) + rng.Uniform(), &wx, &wy);
    candidates_.col(i) << static_cast<float>(wx), static_cast<float>(wy),
        static_cast<float>(rng.Uniform(-kPi, kPi));
  }
}

bool ScanMatchedSampler::ScoreAndDraw(int64_t k, int64_t c, const SensorModel& model,
                                      ThreadPool& pool, Rng& rng) {
  // Kept in proportion to how well their scans match the map (the correction's model).
  loglik_.resize(c);
  pool.ParallelFor(c, [&](int64_t begin, int64_t end, int) {
    model.Score(candidates_.leftCols(c), begin, end, loglik_.data() + begin);
  });
  if (!NormalizeLogWeights(loglik_, weights_)) return false;
  indices_.resize(k);  // k systematic draws among the c candidates
  Resample(ResamplingMethod::kSystematic, weights_, rng, cumulative_, indices_);
  picked_.resize(3, k);
  for (int64_t j = 0; j < k; ++j) picked_.col(j) = candidates_.col(indices_[j]);
  return true;
}

const DistanceField& ScanMatchedSampler::CoarseField() {
  if (coarse_) return *coarse_;
  const OccupancyGrid& g = *grid_;
  const int f = std::max(1, static_cast<int>(std::lround(kPrefilterCell / g.resolution())));
  const int w = (g.width() + f - 1) / f, h = (g.height() + f - 1) / f;
  // A block is an obstacle when any of its cells is; the rest count as free (at least one
  // free cell exists: the map's free cells fall in blocks without an obstacle or not).
  std::vector<int8_t> cells(static_cast<size_t>(w) * h, 0);
  for (int j = 0; j < g.height(); ++j) {
    for (int i = 0; i < g.width(); ++i) {
      if (g.state(i, j) == CellState::kOccupied)
        cells[static_cast<size_t>(j / f) * w + i / f] = 100;
    }
  }
  bool any_free = false;
  for (int8_t v : cells) any_free = any_free || v == 0;
  if (!any_free) cells[0] = 0;  // FromCells needs one; a map of walls only matches nothing
  const OccupancyGrid coarse =
      OccupancyGrid::FromCells(w, h, g.resolution() * f, g.origin(), cells);
  coarse_ = std::make_unique<DistanceField>(coarse, kPrefilterClamp);
  coarse_factor_ = f;
  return *coarse_;
}

bool ScanMatchedSampler::SamplePrefiltered(int64_t k, int candidates_per_pose,
                                           const SensorModel& model, const Observation& observation,
                                           double keep, ThreadPool& pool, Rng& rng) {
  if (!(keep < 1.0)) return Sample(k, candidates_per_pose, model, pool, rng);
  if (grid_ == nullptr || free_cells_.empty() || k < 1) return false;
  const int64_t c = k * candidates_per_pose;
  DrawCandidates(c, rng);
  const DistanceField& field = CoarseField();
  const OccupancyGrid& g = *grid_;
  // End points in coarse cells: the candidate's laser pose in grid axes, the ranges in cells.
  const double cell = g.resolution() * coarse_factor_;
  const float yaw0 = static_cast<float>(g.origin().theta);
  const float clamp = static_cast<float>(kPrefilterClamp);
  std::vector<float> angle, reach;
  for (int b = 0; b < observation.size(); ++b) {
    if (observation.ranges[b] >= observation.max_range) continue;  // no end point
    angle.push_back(observation.beams.angles()[b]);
    reach.push_back(static_cast<float>(observation.ranges[b] / cell));
  }
  cheap_.resize(c);
  pool.ParallelFor(c, [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) {
      float sx, sy, sh;
      SensorPose(candidates_(0, i), candidates_(1, i), candidates_(2, i), observation.mount, &sx,
                 &sy, &sh);
      double gx, gy;
      g.WorldToGrid(sx, sy, &gx, &gy);
      const float cx = static_cast<float>(gx / coarse_factor_),
                  cy = static_cast<float>(gy / coarse_factor_), h = sh - yaw0;
      float sum = 0.0f;
      for (size_t b = 0; b < angle.size(); ++b) {
        const int ex = static_cast<int>(std::floor(cx + reach[b] * std::cos(h + angle[b])));
        const int ey = static_cast<int>(std::floor(cy + reach[b] * std::sin(h + angle[b])));
        const bool inside = ex >= 0 && ey >= 0 && ex < field.width() && ey < field.height();
        const float d = inside ? field.at(ex, ey) : clamp;
        sum += d * d;
      }
      cheap_[i] = sum;
    }
  });
  // The best m (least summed squares; ties by index, so the choice is the same on any thread
  // count), moved to the front in their drawn order, then scored by the model.
  const int64_t m = std::min(c, std::max(k, static_cast<int64_t>(std::ceil(keep * c))));
  order_.resize(c);
  for (int64_t i = 0; i < c; ++i) order_[i] = i;
  auto better = [&](int64_t a, int64_t b) {
    return cheap_[a] < cheap_[b] || (cheap_[a] == cheap_[b] && a < b);
  };
  std::nth_element(order_.begin(), order_.begin() + (m - 1), order_.end(), better);
  std::sort(order_.begin(), order_.begin() + m);
  for (int64_t j = 0; j < m; ++j) candidates_.col(j) = candidates_.col(order_[j]);
  return ScoreAndDraw(k, m, model, pool, rng);
}

}  // namespace racecar_mcl::core
