#include "raslam/map_io/landmarks_csv.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "landmark_fixtures.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/ramf/feature_map.hpp"
#include "test_support.hpp"

namespace raslam::map_io {
namespace {

using raslam::testing::ExactPose;
using raslam::testing::NoFusion;
using raslam::testing::Observe;

using ramf::FeatureMap;
using ramf::FeatureMapOptions;
using ramf::Landmark;

TEST(LandmarksCsv, HoldsTheConfirmedOnes) {
  FeatureMap map(NoFusion());
  map.Update({Observe(5.0, 0.0), Observe(0.0, 5.0)}, {-1, -1}, ExactPose(), Pose2());
  map.Update({Observe(5.0, 0.0)}, {0}, ExactPose(), Pose2());
  const std::string dir = raslam::testing::MakeTempDir();
  WriteLandmarksCsv(map, dir + "/landmarks.csv");
  const std::string text = raslam::testing::ReadText(dir + "/landmarks.csv");
  EXPECT_EQ(text.rfind("id,x,y,radius,sigma_x,sigma_y,times_seen\n0,5,0,0.2,", 0), 0u) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2);
}

TEST(LandmarksCsv, SavedLandmarksReadBackAndGoOnBeingMapped) {
  FeatureMap map(NoFusion());
  map.Update({Observe(5.0, 0.0), Observe(0.0, 5.0)}, {-1, -1}, ExactPose(), Pose2());
  map.Update({Observe(5.0, 0.0), Observe(0.0, 5.0)}, {0, 1}, ExactPose(), Pose2());
  const std::string path = raslam::testing::MakeTempDir() + "/landmarks.csv";
  WriteLandmarksCsv(map, path);
  const auto saved = ReadLandmarksCsv(path);
  ASSERT_EQ(saved.size(), 2u);
  EXPECT_EQ(saved[0].id, 0);
  EXPECT_NEAR(saved[0].position.x(), map.landmarks()[0].position.x(), 1e-9);
  EXPECT_NEAR(saved[0].covariance(0, 0), map.landmarks()[0].covariance(0, 0), 1e-9);
  EXPECT_EQ(saved[1].times_seen, 2u);

  FeatureMap resumed(NoFusion());
  for (const Landmark& l : saved) resumed.AddSaved(l);
  EXPECT_EQ(resumed.confirmed_count(), 2u);
  EXPECT_THROW(resumed.AddSaved(saved[0]), std::invalid_argument);  // the same id twice
  // A new session sees the first landmark again and a new one: the old is updated, the new
  // gets the next id.
  const auto associations = resumed.Associate({Observe(5.0, 0.0), Observe(-5.0, 0.0)}, ExactPose());
  EXPECT_EQ(associations, (std::vector<long>{0, -1}));
  resumed.Update({Observe(5.0, 0.0), Observe(-5.0, 0.0)}, associations, ExactPose(), Pose2());
  EXPECT_EQ(resumed.landmarks()[0].times_seen, 3u);
  EXPECT_EQ(resumed.landmarks().back().id, 2);
}

// Checked with fuzz/landmarks_fuzzer.cpp: a radius of the largest double was written with ten
// digits as 1.797693135e+308, which does not read back.
TEST(LandmarksCsv, ReadsBackExactly) {
  Landmark saved;
  saved.id = 4;
  saved.position = Eigen::Vector2d(0.1 + 0.2, -1.0 / 3.0);
  saved.covariance = Eigen::Vector2d(0.02, 1e-6).asDiagonal();
  saved.radius_meters = std::numeric_limits<double>::max();
  saved.times_seen = 9;
  FeatureMap map;
  map.AddSaved(saved);
  const std::string path = raslam::testing::MakeTempDir() + "/landmarks.csv";
  WriteLandmarksCsv(map, path);
  const auto back = ReadLandmarksCsv(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].id, 4);
  EXPECT_EQ(back[0].position.x(), saved.position.x());
  EXPECT_EQ(back[0].position.y(), saved.position.y());
  EXPECT_EQ(back[0].radius_meters, saved.radius_meters);
  EXPECT_DOUBLE_EQ(back[0].covariance(0, 0), 0.02);
  EXPECT_DOUBLE_EQ(back[0].covariance(1, 1), 1e-6);
  EXPECT_EQ(back[0].times_seen, 9u);
}

TEST(LandmarksCsv, MalformedLinesNameTheFileAndLine) {
  const auto expect_error = [](const std::string& text, std::size_t line) {
    const std::string path = raslam::testing::WriteText("landmarks.csv", text);
    try {
      ReadLandmarksCsv(path);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), line) << e.what();
    }
  };
  expect_error("x,y\n", 1);
  expect_error("id,x,y,radius,sigma_x,sigma_y,times_seen\n0,1,2,0.2,0.1,0.1,3\n1,2,3\n", 3);
  expect_error("id,x,y,radius,sigma_x,sigma_y,times_seen\n0,1,2,0.2,0,0.1,3\n", 2);
  expect_error("id,x,y,radius,sigma_x,sigma_y,times_seen\n0,1,2,0.2,0.1,0.1,3,9\n", 2);
  expect_error("", 0);
}

// fuzz/landmarks_fuzzer.cpp found an id listed twice, which ReadLandmarksCsv read and
// FeatureMap::AddSaved then refused with std::invalid_argument; so did a sigma whose square
// underflows to 0, and the largest long as an id made AddSaved's next id overflow.
TEST(LandmarksCsv, WhatAddSavedWouldRefuseIsAnInputError) {
  const auto expect_error = [](const std::string& rows, std::size_t line, const std::string& words) {
    const std::string path =
        raslam::testing::WriteText("landmarks.csv", "id,x,y,radius,sigma_x,sigma_y,times_seen\n" + rows);
    try {
      ReadLandmarksCsv(path);
      ADD_FAILURE() << "no error for " << rows;
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error("1,2,3,0.1,0.1,0.1,4\n5,0,0,0.1,0.1,0.1,1\n1,5,3,0.1,0.1,0.1,4\n", 4,
               "landmark 1 is listed twice (first on line 2)");
  expect_error("1,2,3,0.1,1e-200,0.1,4\n", 2, "positive finite squares");
  expect_error("1,2,3,0.1,0.1,1e200,4\n", 2, "positive finite squares");
  expect_error("9223372036854775807,2,3,0.1,0.1,0.1,4\n", 2, "leaves no id for a new landmark");
  const std::string path = raslam::testing::WriteText(
      "landmarks.csv", "id,x,y,radius,sigma_x,sigma_y,times_seen\n9223372036854775806,2,3,0.1,0.1,0.1,4\n");
  FeatureMap map;
  for (const Landmark& l : ReadLandmarksCsv(path)) map.AddSaved(l);
  EXPECT_EQ(map.landmarks().size(), 1u);
}

}  // namespace
}  // namespace raslam::map_io
