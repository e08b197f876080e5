#include <gtest/gtest.h>

#include <random>

#include <Eigen/Cholesky>

#include "raslam/core/pose2.hpp"
#include "raslam/core/stage.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

using testing::PosesNear;

TEST(NormalizeAngle, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(NormalizeAngle(0.0), 0.0);
  EXPECT_NEAR(NormalizeAngle(3.0 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(NormalizeAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(NormalizeAngle(2.0 * M_PI + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(NormalizeAngle(-7.0), -7.0 + 2.0 * M_PI, 1e-12);
}

TEST(Pose2, ComposeMatchesMatrixProduct) {
  const Pose2 a(1.0, 2.0, 0.7), b(-0.5, 0.3, -2.0);
  const Pose2 expected = Pose2::FromMatrix(a.matrix() * b.matrix());
  EXPECT_TRUE(PosesNear(expected, a * b, 1e-12, 1e-12));
}

TEST(Pose2, InverseRoundTripsToIdentity) {
  const Pose2 a(3.0, -1.0, 2.5);
  EXPECT_TRUE(PosesNear(Pose2(), a * a.inverse(), 1e-12, 1e-12));
  EXPECT_TRUE(PosesNear(Pose2(), a.inverse() * a, 1e-12, 1e-12));
  EXPECT_TRUE(PosesNear(a, a.inverse().inverse(), 1e-12, 1e-12));
}

TEST(Pose2, BetweenRecoversRelativeMotion) {
  const Pose2 a(1.0, 1.0, 0.3), delta(0.4, -0.1, 0.2);
  EXPECT_TRUE(PosesNear(delta, Between(a, a * delta), 1e-12, 1e-12));
}

TEST(Pose2, TransformsPoints) {
  const Pose2 map_from_robot(1.0, 0.0, M_PI / 2.0);
  const Eigen::Vector2d p = map_from_robot * Eigen::Vector2d(1.0, 0.0);
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 1.0, 1e-12);
}

TEST(Pose2, AdjointMovesRightPerturbationToLeft) {
  // T * exp(xi) == exp(Ad(T) xi) * T, checked to first order with a small xi.
  const Pose2 t(2.0, -1.0, 0.8);
  const Eigen::Vector3d xi(1e-6, -2e-6, 3e-6);
  const Pose2 right = t * Pose2::FromVector(xi);
  const Pose2 left = Pose2::FromVector(t.Adjoint() * xi) * t;
  EXPECT_TRUE(PosesNear(right, left, 1e-11, 1e-11));
}

TEST(Pose2, ComposeJacobiansMatchNumericDifferences) {
  const Pose2 a(0.5, -1.2, 1.1), b(2.0, 0.7, -0.4);
  Eigen::Matrix3d d_a, d_b;
  ComposeJacobians(a, b, &d_a, &d_b);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    step[k] = h;
    const Eigen::Vector3d plus_a = (Pose2::FromVector(a.vector() + step) * b).vector();
    const Eigen::Vector3d minus_a = (Pose2::FromVector(a.vector() - step) * b).vector();
    const Eigen::Vector3d plus_b = (a * Pose2::FromVector(b.vector() + step)).vector();
    const Eigen::Vector3d minus_b = (a * Pose2::FromVector(b.vector() - step)).vector();
    EXPECT_TRUE(((plus_a - minus_a) / (2 * h)).isApprox(d_a.col(k), 1e-6)) << "d_a col " << k;
    EXPECT_TRUE(((plus_b - minus_b) / (2 * h)).isApprox(d_b.col(k), 1e-6)) << "d_b col " << k;
  }
}

TEST(Pose2, ComposeGaussiansPropagatesCovarianceToFirstOrder) {
  std::mt19937 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  PoseGaussian a{Pose2(1.0, 0.0, 0.5), Eigen::Vector3d(0.01, 0.02, 0.001).asDiagonal()};
  PoseGaussian b{Pose2(2.0, 1.0, 0.1), Eigen::Vector3d(0.03, 0.01, 0.002).asDiagonal()};
  const PoseGaussian c = Compose(a, b);
  // Monte Carlo covariance of the composition agrees with the linearised one.
  const int n = 200000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d la = a.covariance.llt().matrixL(), lb = b.covariance.llt().matrixL();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d ea(unit(rng), unit(rng), unit(rng)), eb(unit(rng), unit(rng), unit(rng));
    const Pose2 sample = Pose2::FromVector(a.mean.vector() + la * ea) * Pose2::FromVector(b.mean.vector() + lb * eb);
    Eigen::Vector3d d = sample.vector() - c.mean.vector();
    d.z() = NormalizeAngle(d.z());
    sum += d * d.transpose();
  }
  const Eigen::Matrix3d empirical = sum / n;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(empirical(r, k), c.covariance(r, k), 0.05 * c.covariance.diagonal().maxCoeff());
}

class CountingStage : public Stage {
 public:
  CountingStage() : Stage("counting") {}
  int seen = 0;

 protected:
  void CheckInputs(const Frame& frame) const override {
    if (frame.timestamp.empty()) throw std::logic_error("counting stage needs a timestamp");
  }
  void ProcessFrame(Frame& frame) override {
    ++seen;
    frame.index += 10;
  }
};

TEST(Pipeline, RunsStagesInOrderAndCountsCalls) {
  Pipeline pipeline;
  auto first = std::make_unique<CountingStage>();
  auto* first_raw = first.get();
  pipeline.Add(std::move(first)).Add(std::make_unique<CountingStage>());
  Frame frame;
  frame.timestamp = "1.0";
  pipeline.Process(frame);
  pipeline.Process(frame);
  EXPECT_EQ(first_raw->seen, 2);
  EXPECT_EQ(frame.index, 40u);
  const auto timings = pipeline.Timings();
  ASSERT_EQ(timings.size(), 2u);
  EXPECT_EQ(timings[0].calls, 2u);
  EXPECT_EQ(timings[1].name, "counting");
}

TEST(Pipeline, StageRejectsFrameMissingInputs) {
  CountingStage stage;
  Frame frame;  // no timestamp
  EXPECT_THROW(stage.Process(frame), std::logic_error);
  EXPECT_EQ(stage.seen, 0);
  EXPECT_EQ(stage.timing().calls, 0u);
}

}  // namespace
}  // namespace raslam
