#include "racecar_mcl/sim/pose_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace racecar_mcl {
namespace sim {
namespace {

TEST(PoseError, IsEstimateMinusTruthWithTrackComponents) {
  // Car heading +y; the estimate is 0.1 m to +x (the car's right) and 0.2 m ahead.
  const Pose2 truth{1.0, 2.0, 0.5 * kPi};
  const Pose2 estimate{1.1, 2.2, 0.5 * kPi + 0.05};
  const PoseError e = ComputePoseError(truth, estimate);
  EXPECT_NEAR(e.x, 0.1, 1e-12);
  EXPECT_NEAR(e.y, 0.2, 1e-12);
  EXPECT_NEAR(e.theta, 0.05, 1e-12);
  EXPECT_NEAR(e.distance, std::hypot(0.1, 0.2), 1e-12);
  EXPECT_NEAR(e.along_track, 0.2, 1e-12);
  EXPECT_NEAR(e.cross_track, -0.1, 1e-12);
}

TEST(PoseError, WrapsTheHeadingError) {
  const PoseError e = ComputePoseError(Pose2{0, 0, 3.1}, Pose2{0, 0, -3.1});
  EXPECT_NEAR(e.theta, 2.0 * kPi - 6.2, 1e-12);
  EXPECT_EQ(e.distance, 0.0);
}

TEST(TrajectoryBuffer, ReturnsExactAndInterpolatedPoses) {
  TrajectoryBuffer b(10.0, 0.1);
  Pose2 p;
  EXPECT_EQ(b.At(1.0, &p), TrajectoryBuffer::Lookup::kEmpty);
  ASSERT_TRUE(b.Insert(1.00, Pose2{0.0, 0.0, 3.0}));
  ASSERT_TRUE(b.Insert(1.02, Pose2{0.2, -0.4, -3.0}));  // heading crosses +-pi
  ASSERT_EQ(b.At(1.00, &p), TrajectoryBuffer::Lookup::kOk);
  EXPECT_EQ(p.x, 0.0);
  ASSERT_EQ(b.At(1.02, &p), TrajectoryBuffer::Lookup::kOk);
  EXPECT_EQ(p.y, -0.4);
  ASSERT_EQ(b.At(1.015, &p), TrajectoryBuffer::Lookup::kOk);
  EXPECT_NEAR(p.x, 0.15, 1e-9);
  EXPECT_NEAR(p.y, -0.3, 1e-9);
  // 3.0 -> -3.0 the short way is +0.283 rad through pi; 3/4 of it.
  EXPECT_NEAR(WrapAngle(p.theta - (3.0 + 0.75 * (2.0 * kPi - 6.0))), 0.0, 1e-9);
  EXPECT_EQ(b.At(1.03, &p), TrajectoryBuffer::Lookup::kNotYet);
  EXPECT_EQ(b.At(0.99, &p), TrajectoryBuffer::Lookup::kTooOld);
  EXPECT_EQ(b.At(std::nan(""), &p), TrajectoryBuffer::Lookup::kTooOld);
}

TEST(TrajectoryBuffer, RejectsBadSamplesAndForgetsOldOnes) {
  TrajectoryBuffer b(1.0, 0.1);
  EXPECT_TRUE(b.Insert(0.0, Pose2{}));
  EXPECT_FALSE(b.Insert(0.0, Pose2{1, 0, 0}));   // repeated time
  EXPECT_FALSE(b.Insert(-1.0, Pose2{1, 0, 0}));  // backwards
  EXPECT_FALSE(b.Insert(0.1, Pose2{std::nan(""), 0, 0}));
  EXPECT_FALSE(b.Insert(std::nan(""), Pose2{}));
  EXPECT_EQ(b.size(), 1u);
  for (int k = 1; k <= 30; ++k) ASSERT_TRUE(b.Insert(0.1 * k, Pose2{0.1 * k, 0, 0}));
  Pose2 p;
  EXPECT_EQ(b.At(1.5, &p), TrajectoryBuffer::Lookup::kTooOld);  // beyond the 1 s horizon
  EXPECT_EQ(b.At(2.5, &p), TrajectoryBuffer::Lookup::kOk);
  EXPECT_NEAR(b.newest(), 3.0, 1e-12);
  EXPECT_LE(b.size(), 12u);
  EXPECT_THROW(TrajectoryBuffer(0.0, 0.1), std::invalid_argument);
}

TEST(TrajectoryBuffer, DoesNotInterpolateAcrossGaps) {
  TrajectoryBuffer b(10.0, 0.1);
  ASSERT_TRUE(b.Insert(1.0, Pose2{}));
  ASSERT_TRUE(b.Insert(1.5, Pose2{1, 0, 0}));  // 0.5 s gap: the truth in between is unknown
  Pose2 p;
  EXPECT_EQ(b.At(1.25, &p), TrajectoryBuffer::Lookup::kTooOld);
  EXPECT_EQ(b.At(1.5, &p), TrajectoryBuffer::Lookup::kOk);
}

}  // namespace
}  // namespace sim
}  // namespace racecar_mcl
