#include "racecar_mcl/core/recovery.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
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

/// A long corridor with a pillar near one end and a scan from beside the pillar (at (7, 1),
/// heading 0: 0.5 m before it, on its axis), which fits only there; the beam model holds it.
struct PillarCorridor {
  PillarCorridor() {
    testing::Picture p = testing::Room(200, 40);
    p.Rect(150, 15, 154, 19, 100);
    grid = p.Grid(0.05);
    RaycasterOptions ro;
    ro.max_range = 10.0;
    caster = std::shared_ptr<const Raycaster>(MakeRaycaster("bresenham", grid, ro));
    model = std::make_unique<BeamModel>(SensorModelOptions{}, 10.0, caster);  // sigma_hit 0.2 m
    obs.beams = BeamSet::Even(-3.0f, 3.0f, 60);
    Eigen::Matrix3Xf truth(3, 1);
    truth << 7.0f, 1.0f, 0.0f;
    Eigen::MatrixXf ranges(60, 1);
    caster->Cast(truth, obs.beams, ranges);
    obs.ranges.assign(ranges.data(), ranges.data() + 60);
    obs.max_range = 10.0f;
    model->SetObservation(obs);
  }
  std::shared_ptr<const OccupancyGrid> grid;
  std::shared_ptr<const Raycaster> caster;
  std::unique_ptr<BeamModel> model;
  Observation obs;

  /// How many of `poses` lie within 0.5 m of the truth; every one must be in free space.
  int NearTheTruth(const Eigen::Matrix3Xf& poses) const {
    int near = 0;
    for (int i = 0; i < poses.cols(); ++i) {
      EXPECT_EQ(grid->StateAt(poses(0, i), poses(1, i)), CellState::kFree) << i;
      near += std::hypot(poses(0, i) - 7.0f, poses(1, i) - 1.0f) < 0.5f;
    }
    return near;
  }
};

TEST(ScanMatchedSampler, DrawsFreePosesWhereTheScanFits) {
  PillarCorridor scene;
  const auto& grid = scene.grid;
  const BeamModel& model = *scene.model;
  const Observation& obs = scene.obs;

  ScanMatchedSampler sampler;
  ThreadPool pool(1);
  Rng rng(3);
  EXPECT_FALSE(sampler.Sample(10, 5, model, pool, rng));  // no map yet
  sampler.SetMap(*grid);
  EXPECT_FALSE(sampler.Sample(0, 5, model, pool, rng));
  ASSERT_TRUE(sampler.Sample(200, 200, model, pool, rng));
  ASSERT_EQ(sampler.poses().cols(), 200);
  const int near = scene.NearTheTruth(sampler.poses());
  // 40,000 uniform candidates, ~20 of them within 0.5 m of the truth at a fitting heading:
  // resampled by the scan's likelihood, most of the draws land there.
  EXPECT_GT(near, 100) << "of 200";

  // The coarse pre-filter keeps the fitting candidates: the best tenth by their end points'
  // distances (0.2 m blocks), then the model, lands as many draws there.
  Rng a(3), b(3);
  ASSERT_TRUE(sampler.SamplePrefiltered(200, 200, model, obs, 0.1, pool, a));
  const Eigen::Matrix3Xf one_thread = sampler.poses();
  EXPECT_GT(scene.NearTheTruth(sampler.poses()), 100) << "of 200";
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

TEST(ScanMatchedSampler, ThePrefilterAloneRanksTheFittingCandidatesFirst) {
  // The pre-filter's ranking matters: keeping only k of k x 200 candidates (the best by the
  // coarse field alone) still puts the draws near the truth far more often than chance.
  PillarCorridor scene;
  ScanMatchedSampler sampler;
  sampler.SetMap(*scene.grid);
  ThreadPool pool(1);
  Rng rng(11);
  ASSERT_TRUE(sampler.SamplePrefiltered(200, 200, *scene.model, scene.obs, 1.0 / 200, pool, rng));
  const int near = scene.NearTheTruth(sampler.poses());
  // Uniform draws would put about 200 x (pi 0.25 m^2 / 19 m^2 of free space) = 8 there.
  EXPECT_GT(near, 50) << "of 200";
}

}  // namespace
}  // namespace racecar_mcl::core
