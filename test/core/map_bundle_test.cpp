#include "racecar_mcl/core/map_bundle.h"

#include <gtest/gtest.h>

#include "racecar_mcl/core/beam_model.h"
#include "test_maps.h"

namespace racecar_mcl::core {
namespace {

TEST(BuildMapBundle, BuildsTheRaycasterAndTheSensorModel) {
  auto grid = testing::Clutter().Grid(0.05);
  MapBundleOptions o;
  o.raycaster = "cddt";
  const auto bundle = BuildMapBundle(grid, o, SensorModelOptions{}, 12.0);
  EXPECT_EQ(bundle->grid, grid);
  EXPECT_STREQ(bundle->caster->name(), "cddt");
  EXPECT_DOUBLE_EQ(bundle->caster->options().max_range, 12.0);
  ASSERT_TRUE(bundle->sensor);
  EXPECT_STREQ(bundle->sensor->name(), "beam");
  EXPECT_DOUBLE_EQ(dynamic_cast<const BeamModel&>(*bundle->sensor).table().max_range(), 12.0);
  o.raycaster = "magic";
  EXPECT_THROW(BuildMapBundle(grid, o, SensorModelOptions{}, 12.0), std::invalid_argument);
  EXPECT_THROW(BuildMapBundle(nullptr, MapBundleOptions{}, SensorModelOptions{}, 12.0),
               std::invalid_argument);
}

TEST(BuildMapBundle, FallsBackToTiledLutWhenTheLutWouldNotFit) {
  auto grid = testing::Clutter().Grid(0.05);
  MapBundleOptions o;
  o.raycaster = "lut";
  o.caster.lut_max_memory_mb = 1.0;  // 220 x 160 x 108 x 2 B = 7.3 MiB
  auto bundle = BuildMapBundle(grid, o, SensorModelOptions{}, 10.0);
  EXPECT_STREQ(bundle->caster->name(), "tiled_lut");
  EXPECT_NE(bundle->note.find("tiled_lut"), std::string::npos);
  EXPECT_EQ(bundle->options.raycaster, "lut");  // what was asked for
  EXPECT_EQ(bundle->method, "tiled_lut");       // what was built, for logs and summaries
  std::string note;
  EXPECT_EQ(ChooseRaycaster(*grid, o, SensorModelOptions{}, 10.0, &note), "tiled_lut");
  EXPECT_EQ(note, bundle->note);
  o.caster.lut_max_memory_mb = 1024.0;
  EXPECT_EQ(ChooseRaycaster(*grid, o, SensorModelOptions{}, 10.0, &note), "lut");
  EXPECT_EQ(note, "");
  EXPECT_EQ(BuildMapBundle(grid, o, SensorModelOptions{}, 10.0)->method, "lut");
  SensorModelOptions field;
  field.model = "likelihood_field";  // does not raycast: ray_marching, said so
  EXPECT_EQ(ChooseRaycaster(*grid, o, field, 10.0, &note), "ray_marching");
  EXPECT_NE(note.find("does not raycast"), std::string::npos);
}

TEST(WithSensorModel, SharesTheRaycasterAndRebuildsOnlyWhatChanged) {
  auto grid = testing::Clutter().Grid(0.05);
  const auto bundle = BuildMapBundle(grid, MapBundleOptions{}, SensorModelOptions{}, 10.0);
  EXPECT_EQ(WithSensorModel(bundle, SensorModelOptions{}, 10.0), bundle);  // nothing changed
  SensorModelOptions so;
  so.squash = 5.0;
  const auto next = WithSensorModel(bundle, so, 10.0);
  EXPECT_NE(next, bundle);
  EXPECT_EQ(next->caster, bundle->caster);
  EXPECT_EQ(next->grid, bundle->grid);
  EXPECT_NE(next->sensor, bundle->sensor);
  EXPECT_EQ(next->sensor_options.squash, 5.0);
  EXPECT_EQ(bundle->sensor_options.squash, SensorModelOptions{}.squash);  // the old one kept
  so.sigma_hit = -1.0;
  EXPECT_THROW(WithSensorModel(bundle, so, 10.0), std::invalid_argument);
}

TEST(SameRaycaster, DependsOnMethodRangeUnknownPolicyBinsAndCap) {
  const MapBundleOptions a;
  EXPECT_TRUE(SameRaycaster(a, 10.0, a, 10.0));
  EXPECT_FALSE(SameRaycaster(a, 10.0, a, 12.0));
  MapBundleOptions b = a;
  b.raycaster = "cddt";
  EXPECT_FALSE(SameRaycaster(a, 10.0, b, 10.0));
  b = a;
  b.caster.theta_bins = 216;
  EXPECT_FALSE(SameRaycaster(a, 10.0, b, 10.0));
  b = a;
  b.caster.unknown = UnknownPolicy::kFree;
  EXPECT_FALSE(SameRaycaster(a, 10.0, b, 10.0));
  b = a;
  b.caster.lut_max_memory_mb = 10.0;
  EXPECT_FALSE(SameRaycaster(a, 10.0, b, 10.0));
  b = a;
  b.caster.max_range = 99.0;  // not used: the range is the localizer's
  EXPECT_TRUE(SameRaycaster(a, 10.0, b, 10.0));
}

}  // namespace
}  // namespace racecar_mcl::core
