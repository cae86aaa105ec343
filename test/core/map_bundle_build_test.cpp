#include "racecar_mcl/core/map_bundle_build.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "localizer_world.h"

namespace racecar_mcl::core {
namespace {

using testing::World;

/// The cluttered test map 5 x 6 times: 1100 x 960 cells, more than kInterimMinCells. Its first
/// tile is World's map (walled all round, so World's scans see only it).
std::shared_ptr<const OccupancyGrid> BigClutter() {
  const testing::Picture tile = testing::Clutter();
  testing::Picture big(tile.width * 5, tile.height * 6);
  for (int j = 0; j < big.height; ++j) {
    for (int i = 0; i < big.width; ++i) {
      big.Set(i, j, tile.cells[(j % tile.height) * tile.width + i % tile.width]);
    }
  }
  return big.Grid(0.05);
}

/// Heading bins of the builds below: few, so that lut builds on 1 M cells in about a second.
constexpr int kBins = 8;

/// Ranges [m] of `caster` from 200 seeded poses in the map's first tile, 61 beams each.
Eigen::MatrixXf Ranges(const Raycaster& caster) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> x(0.2f, 10.8f), y(0.2f, 7.8f), th(-3.1f, 3.1f);
  Eigen::Matrix3Xf poses(3, 200);
  for (int k = 0; k < poses.cols(); ++k) poses.col(k) << x(rng), y(rng), th(rng);
  std::vector<float> angles;
  for (int b = 0; b < 61; ++b) angles.push_back(-2.3f + 4.6f * b / 60);
  Eigen::MatrixXf out(61, poses.cols());
  caster.Cast(poses, BeamSet(angles), out);
  return out;
}

TEST(InterimRaycaster, OnlyForASlowBuildOnALargeMap) {
  const auto big = BigClutter();
  ASSERT_GT(big->cell_count(), kInterimMinCells);
  const auto small = testing::Clutter().Grid(0.05);
  MapBundleOptions o;  // lut, interim cddt
  const SensorModelOptions beam;
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "cddt");
  EXPECT_EQ(InterimRaycaster(*small, o, beam, 10.0), "");  // lut builds quickly there
  o.raycaster = "pcddt";
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "cddt");
  o.raycaster = "cddt";
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "");
  o.raycaster = "lut";
  o.interim_raycaster = "ray_marching";
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "ray_marching");
  o.interim_raycaster = "none";
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "");
  o.interim_raycaster = "cddt";
  o.caster.lut_max_memory_mb = 1.0;  // falls back to tiled_lut: quick to build
  EXPECT_EQ(InterimRaycaster(*big, o, beam, 10.0), "");
  o.caster.lut_max_memory_mb = 1024.0;
  SensorModelOptions field;
  field.model = "likelihood_field";  // ray_marching in place of lut
  EXPECT_EQ(InterimRaycaster(*big, o, field, 10.0), "");
}

TEST(BuildMapBundleStaged, HandsOverTheInterimThenTheFullBundleEachComplete) {
  const auto big = BigClutter();
  std::vector<std::shared_ptr<const MapBundle>> got;
  std::vector<double> seconds;
  ThreadPool pool(2);
  MapBundleOptions o;
  o.caster.theta_bins = kBins;
  BuildMapBundleStaged(
      big, o, SensorModelOptions{}, 10.0, /*interim=*/true,
      [&](std::shared_ptr<const MapBundle> b, double s) {
        got.push_back(b);
        seconds.push_back(s);
      },
      &pool);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(got[0]->interim);
  EXPECT_EQ(got[0]->method, "cddt");
  EXPECT_STREQ(got[0]->caster->name(), "cddt");
  EXPECT_EQ(got[0]->options.raycaster, "lut");  // what is coming: reconfigurations judge by it
  EXPECT_EQ(got[0]->note, "interim: cddt serves until lut is built");
  EXPECT_FALSE(got[1]->interim);
  EXPECT_EQ(got[1]->method, "lut");
  EXPECT_EQ(got[1]->grid, big);
  EXPECT_GT(seconds[0], 0.0);
  EXPECT_GT(seconds[1], 0.0);
  // Both were handed over complete: they answer as bundles built on their own.
  const Eigen::MatrixXf full = Ranges(*got[1]->caster);
  RaycasterOptions ro;
  ro.max_range = 10.0;
  ro.theta_bins = kBins;
  EXPECT_EQ((full - Ranges(*MakeRaycaster("lut", big, ro))).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_EQ(
      (Ranges(*got[0]->caster) - Ranges(*MakeRaycaster("cddt", big, ro))).cwiseAbs().maxCoeff(),
      0.0f);
  // Without interim, or on a map where lut builds quickly: the full bundle only.
  got.clear();
  BuildMapBundleStaged(big, o, SensorModelOptions{}, 10.0, /*interim=*/false,
                       [&](std::shared_ptr<const MapBundle> b, double) { got.push_back(b); });
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0]->method, "lut");
  got.clear();
  BuildMapBundleStaged(testing::Clutter().Grid(0.05), MapBundleOptions{}, SensorModelOptions{},
                       10.0, true,
                       [&](std::shared_ptr<const MapBundle> b, double) { got.push_back(b); });
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0]->interim);
}

TEST(BackgroundMapBuild, TheCoreServesFromTheInterimAndSwapsBetweenUpdatesLosingNone) {
  World w;
  LocalizerOptions o = testing::Options();
  o.map.raycaster = "lut";
  o.map.caster.theta_bins = kBins;
  o.scan.max_range = 10.0;
  LocalizerCore core(o);
  BackgroundMapBuild build(BigClutter(), o.map, o.sensor, o.scan.max_range, /*interim=*/true);
  core.SetMap(build.WaitAndTake());
  ASSERT_TRUE(core.map()->interim);  // cddt builds ~20 x faster than lut
  const Raycaster* interim = core.map()->caster.get();
  std::string why;
  ASSERT_TRUE(core.SetInitialPose(w.truth(), testing::Cov(0.1, 0.05), &why)) << why;
  int scans = 0, on_interim = 0, after_swap = 0;
  const Raycaster* full = nullptr;
  // Back and forth along the corridor, until 20 updates after the swap (or 20,000 scans).
  while (after_swap < 20 && scans < 20000) {
    if (auto bundle = build.Take()) {
      ASSERT_EQ(full, nullptr) << "a second full bundle";
      ASSERT_FALSE(bundle->interim);
      core.SetMap(bundle);
      full = core.map()->caster.get();
      EXPECT_EQ(core.map()->grid, bundle->grid);
    }
    w.Drive(Pose2{(scans / 20) % 2 == 0 ? 0.05 : -0.05, 0.0, 0.0});
    const UpdateResult r = core.ProcessScan({w.Scan(), {}, false, w.odom(), 1.0 + 0.025 * scans});
    ++scans;
    ASSERT_EQ(r.status, UpdateResult::Status::kUpdated) << "scan " << scans << ": " << r.message;
    // Each update ran on one whole bundle: the interim one, or the full one once swapped in.
    ASSERT_EQ(core.map()->caster.get(), full ? full : interim);
    (full ? after_swap : on_interim) += 1;
  }
  ASSERT_NE(full, nullptr) << "the lut never arrived";
  EXPECT_STREQ(full->name(), "lut");
  EXPECT_GE(on_interim, 1);
  EXPECT_EQ(core.counters().updates, static_cast<uint64_t>(scans));  // no update lost
  EXPECT_TRUE(build.done());
  ASSERT_EQ(build.built().size(), 2u);
  EXPECT_TRUE(build.built()[0].interim);
  EXPECT_EQ(build.built()[1].method, "lut");
  EXPECT_EQ(build.Take(), nullptr);  // nothing more
}

TEST(BackgroundMapBuild, AFailedBuildIsRethrownToTheTaker) {
  MapBundleOptions o;
  o.raycaster = "magic";
  BackgroundMapBuild build(testing::Clutter().Grid(0.05), o, SensorModelOptions{}, 10.0, true);
  EXPECT_THROW(build.WaitAndTake(), std::invalid_argument);
  EXPECT_TRUE(build.done());
  EXPECT_EQ(build.Take(), nullptr);  // thrown once
  EXPECT_THROW(
      BackgroundMapBuild(nullptr, MapBundleOptions{}, SensorModelOptions{}, 10.0, true, -1),
      std::invalid_argument);
}

}  // namespace
}  // namespace racecar_mcl::core
