// `raslam simulate` as a user runs it: the log it writes reads back, its relations are the truth's,
// and bad flags are usage errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "test_support.hpp"

namespace raslam {
namespace {

testing::ProgramOutcome RunTool(const std::string& arguments) { return testing::RunProgram("raslam", arguments); }

TEST(SimulateCli, WritesALogWhoseScansAreTheTruthsAndRelationsFromIt) {
  const std::string out = testing::MakeTempDir() + "/office";
  const testing::ProgramOutcome o = RunTool(
      "simulate --world office --seed 3 --width-m 50 --height-m 40 --beams 361 --range-m 80 --rate-hz 10 "
      "--translation-scale 0.01 --drift-deg-per-m 0.5 --walkers 2 --out " +
      out);
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("dead reckoning"), std::string::npos) << o.out;
  const Trajectory truth = io::ReadTum(out + "/truth.tum");
  std::vector<Frame> frames;
  io::CarmenReader reader(out + "/log.clf");
  Frame frame;
  while (reader.Next(frame)) frames.push_back(frame);
  ASSERT_EQ(frames.size(), truth.size());
  ASSERT_GT(frames.size(), 1000u);  // two laps of a 150-400 m loop at 0.6 m/s and 10 Hz
  for (std::size_t k = 0; k < frames.size(); k += 97) {
    EXPECT_EQ(frames[k].timestamp, truth[k].timestamp);
    EXPECT_EQ(frames[k].scan.ranges_meters.size(), 361u);
    EXPECT_EQ(frames[k].scan.no_return_range_meters, 80.0);  // the laser's range, from ROBOTLASER1
    EXPECT_NEAR(frames[k].scan.angle_increment_radians, M_PI / 360.0, 1e-9);
    ASSERT_TRUE(frames[k].odom_from_robot.has_value());
  }
  // The odometry is 1 % long and drifts 0.5 deg/m: by the end it is well off the truth.
  EXPECT_GT((frames.back().odom_from_robot->translation() - truth.back().pose.translation()).norm(), 1.0);

  const std::vector<Relation> relations = io::ReadRelations(out + "/relations.txt");
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < truth.size(); ++i) index[truth[i].timestamp] = i;
  std::size_t revisits = 0;
  for (const Relation& relation : relations) {
    const std::size_t i = index.at(relation.timestamp1), j = index.at(relation.timestamp2);
    // truth.tum holds 6 decimals; the relations 9: they agree to a few micrometres.
    EXPECT_TRUE(testing::PosesNear(Between(truth[i].pose, truth[j].pose), relation.first_from_second, 1e-5, 1e-5));
    revisits += truth[j].time_seconds - truth[i].time_seconds >= 60.0;
  }
  EXPECT_GT(revisits, 10u);  // the loop is driven twice
  const eval::RelationErrors perfect = eval::EvaluateRelations(relations, truth);
  EXPECT_EQ(perfect.relations_used, relations.size());
  EXPECT_LT(perfect.translation_meters.mean, 1e-5);
}

TEST(SimulateCli, SameFlagsSameLog) {
  const std::string dir = testing::MakeTempDir();
  const std::string flags = "simulate --world park --seed 2 --width-m 60 --height-m 60 --rate-hz 2 --out ";
  ASSERT_EQ(RunTool(flags + dir + "/a").status, 0);
  ASSERT_EQ(RunTool(flags + dir + "/b").status, 0);
  EXPECT_EQ(testing::ReadText(dir + "/a/log.clf"), testing::ReadText(dir + "/b/log.clf"));
  EXPECT_EQ(testing::ReadText(dir + "/a/relations.txt"), testing::ReadText(dir + "/b/relations.txt"));
}

TEST(SimulateCli, BadFlagsAreUsageErrorsAndWriteNothing) {
  const std::string dir = testing::MakeTempDir();
  const std::string out = " --out " + dir + "/x";
  const std::vector<std::string> cases = {out,               // no --world
                                          "--world office",  // no --out
                                          "--world moon" + out,
                                          "--world office --beams 1" + out,
                                          "--world park --rate-hz fast" + out,
                                          "--world park --walkers 2.5" + out,
                                          "--world park --teleport 1" + out,
                                          "--world office --width-m 10" + out,  // outside the office's sizes
                                          "--world office --seed 1 --seed 2" + out};
  for (const std::string& flags : cases) {
    const testing::ProgramOutcome o = RunTool("simulate " + flags);
    EXPECT_EQ(o.status, 2) << flags << "\n" << o.err;
    EXPECT_NE(o.err.find("usage"), std::string::npos) << flags << "\n" << o.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/x"));
}

}  // namespace
}  // namespace raslam
