#include "racecar_mcl/core/recovery.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "racecar_mcl/core/beam_model.h"
#include "test_maps.h"

namespace racecar_mcl::core {
namespace {

TEST(RecoveryOptions, RejectsBadValues) {
  auto bad = [](auto edit) {
    RecoveryOptions o;
    edit(o);
    EXPECT_THROW(o.Validate(), std::invalid_argument);
  };
  bad([](RecoveryOptions& o) { o.alpha_slow = -0.01; });
  bad([](RecoveryOptions& o) { o.alpha_slow = 1.0; });
  bad([](RecoveryOptions& o) { o.alpha_fast = o.alpha_slow; });
  bad([](RecoveryOptions& o) { o.alpha_fast = 1.5; });
  bad([](RecoveryOptions& o) { o.lost_drop = std::nan(""); });
  bad([](RecoveryOptions& o) { o.lost_after = 0; });
  bad([](RecoveryOptions& o) { o.inject_fraction = 1.5; });
  bad([](RecoveryOptions& o) { o.candidates_per_particle = 0; });
  bad([](RecoveryOptions& o) { o.global_candidates = -1; });
  EXPECT_NO_THROW(RecoveryOptions{}.Validate());
  EXPECT_TRUE(RecoveryOptions{}.active());
  // amcl's example files set both rates to 0: valid, recovery off.
  for (const auto& [slow, fast] : {std::pair{0.0, 0.0}, std::pair{0.0, 0.1}, std::pair{0.5, 0.0}}) {
    RecoveryOptions o;
    o.alpha_slow = slow;
    o.alpha_fast = fast;
    EXPECT_NO_THROW(o.Validate()) << slow << " " << fast;
    EXPECT_FALSE(o.active()) << slow << " " << fast;
  }
}

// With a rate of 0 the monitor may still say lost, but nothing is injected, not even after a
// global start (amcl without recovery).
TEST(RecoveryPolicy, InjectsNothingWithARateOfZero) {
  RecoveryOptions o;
  o.alpha_slow = 0.0;
  o.alpha_fast = 0.0;
  RecoveryPolicy policy(o);
  policy.StartGlobal();
  double t = 0.0;
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(policy.AfterCorrection(k < 100 ? -1.0 : -5.0, t += 0.1).inject_fraction, 0.0) << k;
  }
}

TEST(RecoveryPolicy, LostOnlyAfterTheDropLastsLostAfterCorrections) {
  RecoveryOptions o;
  o.lost_drop = 1.0;
  o.lost_after = 5;
  o.alpha_fast = 1.0;  // the short-term average is the last scan: the counts are exact
  RecoveryPolicy policy(o);
  double t = 0.0;
  for (int k = 0; k < 50; ++k)
    EXPECT_EQ(policy.AfterCorrection(-1.0, t += 0.1).inject_fraction, 0.0);
  // A dip of 4 corrections is not a kidnapping.
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(policy.AfterCorrection(-3.0, t += 0.1).lost);
  EXPECT_FALSE(policy.AfterCorrection(-1.0, t += 0.1).lost);
  // A drop of 5: lost at the fifth, once, and particles are injected while it lasts.
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(policy.AfterCorrection(-3.0, t += 0.1).lost);
  const RecoveryDecision d = policy.AfterCorrection(-3.0, t += 0.1);
  EXPECT_TRUE(d.lost);
  EXPECT_TRUE(d.became_lost);
  EXPECT_DOUBLE_EQ(d.inject_fraction, o.inject_fraction);
  const RecoveryDecision still = policy.AfterCorrection(-3.0, t += 0.1);
  EXPECT_TRUE(still.lost);
  EXPECT_FALSE(still.became_lost);
  EXPECT_FALSE(policy.AfterCorrection(-1.0, t += 0.1).lost);  // found again
  // Disabled: the monitor still reports, nothing is injected.
  o.enabled = false;
  policy.SetOptions(o);
  RecoveryDecision off;
  for (int k = 0; k < 6; ++k) off = policy.AfterCorrection(-5.0, t += 0.1);
  EXPECT_TRUE(off.lost);
  EXPECT_EQ(off.inject_fraction, 0.0);
  policy.Reset();
  EXPECT_FALSE(policy.lost());
}

TEST(RecoveryPolicy, InjectsForGlobalInjectDurationOfScanTimeAfterAGlobalStart) {
  // The default (10 s, 5 %), a shorter phase with another share, and none at all.
  RecoveryOptions shorter;
  shorter.global_inject_duration = 3.0;
  shorter.global_inject_fraction = 0.2;
  RecoveryOptions none;
  none.global_inject_duration = 0.0;
  for (const RecoveryOptions& o : {RecoveryOptions{}, shorter, none}) {
    for (const double rate : {40.0, 5.0}) {
      RecoveryPolicy policy(o);
      policy.StartGlobal();
      const double t0 = 123.0;
      int injecting = 0;
      for (int k = 0; k < static_cast<int>(20 * rate); ++k) {
        const RecoveryDecision d = policy.AfterCorrection(-1.0, t0 + k / rate);
        if (d.inject_fraction > 0.0) {
          ++injecting;
          EXPECT_DOUBLE_EQ(d.inject_fraction, o.global_inject_fraction);
          EXPECT_LT(k / rate, o.global_inject_duration) << rate;
        }
      }
      EXPECT_EQ(injecting, static_cast<int>(std::ceil(o.global_inject_duration * rate)))
          << rate << " " << o.global_inject_duration;
      // A new initial pose ends the phase at once.
      policy.StartGlobal();
      policy.Reset();
      EXPECT_EQ(policy.AfterCorrection(-1.0, 500.0).inject_fraction, 0.0);
    }
  }
}

TEST(ScanMatchedSampler, DrawsFreePosesWhereTheScanFits) {
  // A long corridor with a pillar near one end: a scan from beside the pillar fits only there.
  testing::Picture p = testing::Room(200, 40);
  p.Rect(150, 15, 154, 19, 100);
  auto grid = p.Grid(0.05);
  RaycasterOptions ro;
  ro.max_range = 10.0;
  auto caster = std::shared_ptr<const Raycaster>(MakeRaycaster("bresenham", grid, ro));
  BeamModel model(SensorModelOptions{}, 10.0, caster);  // sigma_hit 0.2 m
  Observation obs;
  obs.beams = BeamSet::Even(-3.0f, 3.0f, 60);
  Eigen::Matrix3Xf truth(3, 1);
  truth << 7.0f, 1.0f, 0.0f;  // 0.5 m before the pillar, on its axis
  Eigen::MatrixXf ranges(60, 1);
  caster->Cast(truth, obs.beams, ranges);
  obs.ranges.assign(ranges.data(), ranges.data() + 60);
  obs.max_range = 10.0f;
  model.SetObservation(obs);

  ScanMatchedSampler sampler;
  ThreadPool pool(1);
  Rng rng(3);
  EXPECT_FALSE(sampler.Sample(10, 5, model, pool, rng));  // no map yet
  sampler.SetMap(*grid);
  EXPECT_FALSE(sampler.Sample(0, 5, model, pool, rng));
  ASSERT_TRUE(sampler.Sample(200, 200, model, pool, rng));
  ASSERT_EQ(sampler.poses().cols(), 200);
  int near = 0;
  for (int i = 0; i < 200; ++i) {
    const auto pose = sampler.poses().col(i);
    EXPECT_EQ(grid->StateAt(pose(0), pose(1)), CellState::kFree) << i;
    near += std::hypot(pose(0) - 7.0f, pose(1) - 1.0f) < 0.5f;
  }
  // 40,000 uniform candidates, ~20 of them within 0.5 m of the truth at a fitting heading:
  // resampled by the scan's likelihood, most of the draws land there.
  EXPECT_GT(near, 100) << "of 200";

  // The coarse pre-filter keeps the fitting candidates: the best tenth by their end points'
  // distances (0.2 m blocks), then the model, lands as many draws there.
  Rng a(3), b(3);
  ASSERT_TRUE(sampler.SamplePrefiltered(200, 200, model, obs, 0.1, pool, a));
  const Eigen::Matrix3Xf one_thread = sampler.poses();
  int near_prefiltered = 0;
  for (int i = 0; i < 200; ++i) {
    const auto pose = sampler.poses().col(i);
    EXPECT_EQ(grid->StateAt(pose(0), pose(1)), CellState::kFree) << i;
    near_prefiltered += std::hypot(pose(0) - 7.0f, pose(1) - 1.0f) < 0.5f;
  }
  EXPECT_GT(near_prefiltered, 100) << "of 200";
  ThreadPool two(2);  // the same draw on any thread count
  ASSERT_TRUE(sampler.SamplePrefiltered(200, 200, model, obs, 0.1, two, b));
  EXPECT_EQ(sampler.poses(), one_thread);
  // keep 1 is Sample itself.
  Rng c(5), d(5);
  ASSERT_TRUE(sampler.Sample(50, 40, model, pool, c));
  const Eigen::Matrix3Xf plain = sampler.poses();
  ASSERT_TRUE(sampler.SamplePrefiltered(50, 40, model, obs, 1.0, pool, d));
  EXPECT_EQ(sampler.poses(), plain);
}

TEST(ScanMatchedSampler, APrefilterThatKeepsFewCandidatesFindsLessThanOneThatKeepsMany) {
  // The pre-filter's ranking matters: keeping only k of k x 200 candidates (the best by the
  // coarse field alone) still puts the draws near the truth far more often than chance.
  testing::Picture p = testing::Room(200, 40);
  p.Rect(150, 15, 154, 19, 100);
  auto grid = p.Grid(0.05);
  RaycasterOptions ro;
  ro.max_range = 10.0;
  auto caster = std::shared_ptr<const Raycaster>(MakeRaycaster("bresenham", grid, ro));
  BeamModel model(SensorModelOptions{}, 10.0, caster);
  Observation obs;
  obs.beams = BeamSet::Even(-3.0f, 3.0f, 60);
  Eigen::Matrix3Xf truth(3, 1);
  truth << 7.0f, 1.0f, 0.0f;
  Eigen::MatrixXf ranges(60, 1);
  caster->Cast(truth, obs.beams, ranges);
  obs.ranges.assign(ranges.data(), ranges.data() + 60);
  obs.max_range = 10.0f;
  model.SetObservation(obs);
  ScanMatchedSampler sampler;
  sampler.SetMap(*grid);
  ThreadPool pool(1);
  Rng rng(11);
  ASSERT_TRUE(sampler.SamplePrefiltered(200, 200, model, obs, 1.0 / 200, pool, rng));
  int near = 0;
  for (int i = 0; i < 200; ++i) {
    near += std::hypot(sampler.poses()(0, i) - 7.0f, sampler.poses()(1, i) - 1.0f) < 0.5f;
  }
  // Uniform draws would put about 200 x (pi 0.25 m^2 / 16 m^2) = 10 there.
  EXPECT_GT(near, 50) << "of 200";
}

}  // namespace
}  // namespace racecar_mcl::core
