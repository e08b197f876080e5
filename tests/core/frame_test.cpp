#include <gtest/gtest.h>

#include "raslam/core/frame.hpp"

namespace raslam {
namespace {

// A trunk 5 m ahead whose fitted radius and centre range are correlated, as on a short arc.
FeatureObservation ShortArcObservation() {
  FeatureObservation o;
  o.center_robot = Eigen::Vector2d(5.0, 0.0);
  o.radius_meters = 0.2;
  o.covariance = Eigen::Vector2d(4e-4, 1e-4).asDiagonal();
  o.radius_variance = 1e-4;
  o.center_radius_covariance = Eigen::Vector2d(1.5e-4, 0.0);
  return o;
}

// Hand-computed: gain k = Σ_cρ / (σ_ρ² + var r) = (1.5e-4, 0) / 2e-4 = (0.75, 0); the centre
// moves by k (0.22 − 0.2) = 0.015 m along the beam and its variance there drops by k Σ_cρᵀ.
TEST(GivenRadius, ConditionsTheCentreOnTheRadius) {
  const FeatureObservation given = GivenRadius(ShortArcObservation(), 0.22, 1e-4);
  EXPECT_NEAR(given.center_robot.x(), 5.015, 1e-12);
  EXPECT_NEAR(given.center_robot.y(), 0.0, 1e-12);
  EXPECT_NEAR(given.covariance(0, 0), 4e-4 - 0.75 * 1.5e-4, 1e-15);
  EXPECT_NEAR(given.covariance(1, 1), 1e-4, 1e-15);
  EXPECT_NEAR(given.covariance(0, 1), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(given.radius_meters, 0.22);
  EXPECT_EQ(given.radius_variance, 0.0);
  EXPECT_TRUE(given.center_radius_covariance.isZero());
}

// An exactly known radius (variance 0) removes all of the centre's variance that the radius
// explains; what is left is the variance of the centre given the radius.
TEST(GivenRadius, ExactRadiusGivesTheConditionalVariance) {
  const FeatureObservation given = GivenRadius(ShortArcObservation(), 0.2, 0.0);
  EXPECT_NEAR(given.center_robot.x(), 5.0, 1e-12);
  EXPECT_NEAR(given.covariance(0, 0), 4e-4 - 1.5e-4 * 1.5e-4 / 1e-4, 1e-15);
}

// Detections without a radius variance (Victoria Park's) are left as they are.
TEST(GivenRadius, ObservationWithoutRadiusVarianceIsUnchanged) {
  FeatureObservation o = ShortArcObservation();
  o.radius_variance = 0.0;
  const FeatureObservation given = GivenRadius(o, 0.5, 1e-4);
  EXPECT_EQ(given.center_robot, o.center_robot);
  EXPECT_EQ(given.covariance, o.covariance);
  EXPECT_EQ(given.radius_meters, o.radius_meters);
}

/// Frames 0, 1, ..., count - 1 (their index), then the end.
class CountingSource : public FrameSource {
 public:
  explicit CountingSource(std::size_t count) : count_(count) {}
  bool Next(Frame& frame) override {
    if (next_ == count_) return false;
    frame.index = next_++;
    return true;
  }
  std::size_t read() const { return next_; }

 private:
  std::size_t count_;
  std::size_t next_ = 0;
};

TEST(FirstFrames, PassesTheFirstFramesThenEndsWithoutReadingFurther) {
  CountingSource source(10);
  FirstFrames first(source, 3);
  Frame frame;
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(first.Next(frame));
    EXPECT_EQ(frame.index, i);
  }
  EXPECT_FALSE(first.Next(frame));
  EXPECT_FALSE(first.Next(frame));
  EXPECT_EQ(source.read(), 3u);  // the fourth frame is never read
}

TEST(FirstFrames, EndsWithAShorterSource) {
  CountingSource source(2);
  FirstFrames first(source, 5);
  Frame frame;
  EXPECT_TRUE(first.Next(frame));
  EXPECT_TRUE(first.Next(frame));
  EXPECT_FALSE(first.Next(frame));
}

}  // namespace
}  // namespace raslam
