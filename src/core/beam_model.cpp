#include "racecar_mcl/core/beam_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace racecar_mcl {

namespace {

void Require(bool ok, const std::string& what, double value) {
  if (!ok) throw std::invalid_argument("beam model " + what + ", got " + std::to_string(value));
}

}  // namespace

void BeamModelOptions::Validate() const {
  const std::pair<const char*, double> weights[] = {
      {"z_hit", z_hit}, {"z_short", z_short}, {"z_max", z_max}, {"z_rand", z_rand}};
  for (const auto& w : weights) {
    Require(std::isfinite(w.second) && w.second >= 0.0,
            std::string(w.first) + " must be finite and >= 0", w.second);
  }
  Require(z_rand > 0.0, "z_rand must be > 0 (no reading may be impossible)", z_rand);
  const double sum = z_hit + z_short + z_max + z_rand;
  Require(std::abs(sum - 1.0) <= 1e-6, "weights z_hit + z_short + z_max + z_rand must sum to 1",
          sum);
  Require(std::isfinite(sigma_hit) && sigma_hit > 0.0, "sigma_hit must be finite and > 0 [m]",
          sigma_hit);
  Require(std::isfinite(lambda_short) && lambda_short > 0.0,
          "lambda_short must be finite and > 0 [1/m]", lambda_short);
  // No lidar measures less than 10 cm or more than 10 km; outside that the float tables
  // underflow (a fuzzed 1e-302 m made the bin width 0).
  Require(max_range >= 0.1 && max_range <= 1e4, "max_range must be in [0.1, 1e4] m", max_range);
  Require(table_size >= 10 && table_size <= 4000, "table_size must be in [10, 4000]", table_size);
  Require(std::isfinite(squash) && squash > 0.0, "squash must be finite and > 0", squash);
}

BeamModel::BeamModel(const BeamModelOptions& options)
    : options_((options.Validate(), options)),
      bins_(options.table_size),
      bin_width_(options.max_range / (options.table_size - 1)) {
  const int n = bins_;
  prob_.assign(static_cast<size_t>(n) * n, 0.0);
  std::vector<double> hit(n), shrt(n);
  const double sigma_bins = options_.sigma_hit / bin_width_;
  const double lambda_bins = options_.lambda_short * bin_width_;  // per bin
  for (int d = 0; d < n; ++d) {
    double hit_sum = 0.0, short_sum = 0.0;
    for (int z = 0; z < n; ++z) {
      const double e = (z - d) / sigma_bins;
      hit[z] = std::exp(-0.5 * e * e);
      hit_sum += hit[z];
      double s = 0.0;
      if (z < d) {
        s = options_.short_model == BeamModelOptions::ShortModel::kLinear
                ? 2.0 / d * (1.0 - static_cast<double>(z) / d)
                : lambda_bins * std::exp(-lambda_bins * z);
      }
      shrt[z] = s;
      short_sum += s;
    }
    for (int z = 0; z < n; ++z) {
      double p = options_.z_hit * hit[z] / hit_sum + options_.z_rand / n;
      if (short_sum > 0.0) p += options_.z_short * shrt[z] / short_sum;
      if (z == n - 1) p += options_.z_max;
      prob_[z * n + d] = p;
    }
    // With d = 0 there is no room for a short reading: renormalise what is left.
    double column = 0.0;
    for (int z = 0; z < n; ++z) column += prob_[z * n + d];
    for (int z = 0; z < n; ++z) prob_[z * n + d] /= column;
  }
  log_prob_.resize(prob_.size());
  for (size_t k = 0; k < prob_.size(); ++k) {
    log_prob_[k] = static_cast<float>(std::log(prob_[k]) / options_.squash);
  }
}

int BeamModel::Bin(double range) const {
  if (!(range >= 0.0)) return -1;  // NaN too
  const double b = std::round(range / bin_width_);
  return b >= bins_ - 1 ? bins_ - 1 : static_cast<int>(b);
}

double BeamModel::LogLikelihood(const float* observed, const float* expected, int n) const {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const int z = Bin(observed[i]), d = Bin(expected[i]);
    if (z < 0 || d < 0) continue;
    sum += log_prob_[z * bins_ + d];
  }
  return sum;
}

RangeScoreTable BeamModel::score_table() const {
  RangeScoreTable t;
  t.log_p = log_prob_.data();
  t.bins = bins_;
  t.bins_per_metre = static_cast<float>(1.0 / bin_width_);
  return t;
}

void BeamModel::ObservedRows(const std::vector<float>& observed, std::vector<int32_t>* rows) const {
  rows->resize(observed.size());
  for (size_t b = 0; b < observed.size(); ++b) {
    (*rows)[b] = std::max(0, Bin(observed[b])) * bins_;
  }
}

}  // namespace racecar_mcl
