// Example 07: your own stage and your own measurement in the pipeline.
//
// Examples 02 and 06 ran the stages a mode is made of. A robot program often knows more than a
// log does: that part of the laser's view is the robot itself (an arm, a mast, a bumper), or
// where the robot is from another sensor (GPS, UWB beacons). This walkthrough adds both to mode
// raslam through pipeline::Plugins, on a simulated run whose truth is known, and prints what
// each changes:
//   1. a stage, run after preprocessing, that drops the scan points inside a region of the robot
//      frame (here an arm that sits in front of the laser and moves with the robot);
//   2. a likelihood term the particle filter weighs beside the grid and the landmarks: a noisy
//      position fix, handed to the term by the program when one arrives (once a second). It
//      matters where the scans cannot help: here the laser is blinded for 40 s.
//
//   raslam_example_07_custom_stage
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include <raslam/pipeline/slam.hpp>
#include <raslam/raslam.hpp>

namespace {

// 1. A stage: the public Process of raslam::Stage times it and calls ProcessFrame. After
//    preprocessing, frame.points_robot holds the scan's points (robot frame) and
//    frame.point_beams the beam of each. Points inside the box go; their beams are listed in
//    frame.dropped_beams, so the occupancy grid does not take them as walls either.
class DropRegionStage : public raslam::Stage {
 public:
  DropRegionStage(Eigen::Vector2f low, Eigen::Vector2f high) : Stage("drop_region"), low_(low), high_(high) {}
  std::size_t dropped() const { return dropped_; }

 protected:
  void ProcessFrame(raslam::Frame& frame) override {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < frame.points_robot.size(); ++i) {
      const Eigen::Vector2f& p = frame.points_robot[i];
      if ((p.array() >= low_.array()).all() && (p.array() <= high_.array()).all()) {
        frame.dropped_beams.push_back(frame.point_beams[i]);
        ++dropped_;
        continue;
      }
      frame.points_robot[kept] = p;
      frame.point_beams[kept] = frame.point_beams[i];
      ++kept;
    }
    frame.points_robot.resize(kept);
    frame.point_beams.resize(kept);
  }

 private:
  Eigen::Vector2f low_, high_;
  std::size_t dropped_ = 0;
};

// 2. A likelihood term: log p(z | map_from_robot) for the frame being processed. With a fix,
//    z is a position with an isotropic standard deviation; without one, the same value for
//    every pose, which leaves the filter's weights as they are.
class PositionFixTerm : public raslam::gpf::LikelihoodTerm {
 public:
  void SetFix(const Eigen::Vector2d& map_position, double stddev_meters) {
    fix_ = map_position;
    stddev_ = stddev_meters;
  }
  void Clear() { fix_.reset(); }
  std::string name() const override { return "position_fix"; }

 protected:
  double ComputeLogLikelihood(const raslam::Pose2& map_from_robot) const override {
    if (!fix_) return 0.0;
    return -0.5 * (map_from_robot.translation() - *fix_).squaredNorm() / (stddev_ * stddev_);
  }

 private:
  std::optional<Eigen::Vector2d> fix_;
  double stddev_ = 1.0;
};

// The arm: a bar 0.4 m ahead of the laser, from 0.1 to 0.3 m to its left. Every beam it crosses
// returns from it, in every scan, wherever the robot is.
void PutTheArmInView(raslam::LaserScan& scan) {
  for (std::size_t i = 0; i < scan.ranges_meters.size(); ++i) {
    const double bearing = scan.angle_min_radians + static_cast<double>(i) * scan.angle_increment_radians;
    if (std::cos(bearing) <= 0.0) continue;
    const double y = 0.4 * std::tan(bearing);
    const float range = static_cast<float>(0.4 / std::cos(bearing));
    if (y >= 0.1 && y <= 0.3 && range < scan.ranges_meters[i]) scan.ranges_meters[i] = range;
  }
}

constexpr double kBlindFromSeconds = 140.0;
constexpr double kBlindSeconds = 40.0;

struct Result {
  double relation_error_meters = 0.0;
  double absolute_error_meters = 0.0;  // RMSE of the positions against the truth, after alignment
  std::size_t dropped = 0;
  double blind_max_error_meters = 0.0;  // the largest position error in the blind stretch
};

// The 40 s in which the laser is blinded, in the runs that blind it.
bool InBlindStretch(double time_seconds) {
  return time_seconds >= kBlindFromSeconds && time_seconds < kBlindFromSeconds + kBlindSeconds;
}

// 3. The plugins: the stage at its point, the term for the filter. The Slam owns the stage;
//    the program keeps plain pointers to hand them what they need.
struct ProgramPlugins {
  raslam::pipeline::Plugins plugins;  // for the Slam
  DropRegionStage* region = nullptr;  // the stage, when there is one
  std::shared_ptr<PositionFixTerm> fix_term;
};

ProgramPlugins MakePlugins(bool drop_stage, bool fixes) {
  ProgramPlugins program;
  if (drop_stage) {
    auto stage = std::make_unique<DropRegionStage>(Eigen::Vector2f(0.35f, 0.05f), Eigen::Vector2f(0.45f, 0.35f));
    program.region = stage.get();
    program.plugins.stages.emplace_back(raslam::pipeline::StagePoint::kAfterPreprocessing, std::move(stage));
  }
  program.fix_term = std::make_shared<PositionFixTerm>();
  if (fixes) program.plugins.likelihood_terms.push_back(program.fix_term);
  return program;
}

// 4. The program's loop: a frame from the sensors, a fix when one is due, then AddFrame. The
//    map frame is the first pose's; a real program would place its fixes in it through a known
//    transform. Here the fix is the true position with 2 cm of noise (RTK GPS, or UWB beacons
//    nearby), once a second.
void RunFrames(raslam::sim::Simulator& simulator, bool arm, bool blind, bool fixes, PositionFixTerm& fix_term,
               raslam::pipeline::Slam& slam) {
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::optional<raslam::Pose2> world_from_map;
  double next_fix_time = 0.0;
  raslam::Frame frame;
  while (simulator.Next(frame)) {
    if (arm) PutTheArmInView(frame.scan);
    // A laser blinded for 40 s (fog, a cover left on): no returns, the odometry alone moves the
    // robot, and nothing of the map tells it where it went.
    if (blind && InBlindStretch(frame.time_seconds))
      for (float& range : frame.scan.ranges_meters) range = static_cast<float>(frame.scan.no_return_range_meters);
    const raslam::Pose2 truth = simulator.ground_truth().back().pose;
    if (!world_from_map) world_from_map = truth;
    fix_term.Clear();
    if (fixes && frame.time_seconds >= next_fix_time) {
      const Eigen::Vector2d position = (world_from_map->inverse() * truth).translation();
      fix_term.SetFix(position + Eigen::Vector2d(noise(random), noise(random)), 0.02);
      next_fix_time = frame.time_seconds + 1.0;
    }
    slam.AddFrame(frame);
  }
}

// 5. Scored against the truth: the relation error (the field's metric, consecutive poses 1 s
//    apart), and the absolute error of the positions (after the best rigid alignment).
Result Score(const raslam::Trajectory& ground_truth, const raslam::Trajectory& laser_trajectory) {
  Result result;
  result.relation_error_meters =
      raslam::eval::EvaluateRelations(raslam::sim::RelationsFromTruth(ground_truth), laser_trajectory)
          .translation_meters.mean;
  std::vector<raslam::eval::PositionFix> truth;
  for (const raslam::StampedPose& p : ground_truth) truth.push_back({p.time_seconds, p.pose.translation()});
  raslam::eval::AbsoluteTrajectoryOptions every_pose;  // exact truth: no fix is a fault
  every_pose.max_speed_meters_per_second = 1e9;
  every_pose.residual_gate_rounds = 0;
  every_pose.residual_gate_factor = 1e9;
  result.absolute_error_meters =
      raslam::eval::EvaluateAbsoluteTrajectory(laser_trajectory, truth, every_pose).rmse_meters;
  // Where the robot was while the laser was blind: the positions of that stretch against the
  // truth, after the rigid alignment of the rest of the run.
  std::vector<Eigen::Vector2d> seen, seen_truth;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (InBlindStretch(truth[i].time_seconds)) continue;
    seen.push_back(laser_trajectory[i].pose.translation());
    seen_truth.push_back(truth[i].position_meters);
  }
  const raslam::Pose2 truth_from_map = raslam::eval::AlignRigid2D(seen, seen_truth);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!InBlindStretch(truth[i].time_seconds)) continue;
    const double error = (truth_from_map * laser_trajectory[i].pose.translation() - truth[i].position_meters).norm();
    result.blind_max_error_meters = std::max(result.blind_max_error_meters, error);
  }
  return result;
}

// One simulated run of mode raslam with odometry: the demo building, the same noise each time.
Result RunOnce(bool arm, bool drop_stage, bool blind, bool fixes) {
  // Wheels that read 3 % long and drift 1 degree per metre: harmless while the laser sees.
  raslam::sim::SimulatorOptions robot;
  robot.odometry.bias.translation_scale_error = 0.03;
  robot.odometry.bias.heading_drift_radians_per_meter = 1.0 * M_PI / 180.0;
  raslam::sim::Simulator simulator(raslam::sim::MakeDemoWorld(), raslam::sim::MakeDemoPath(), robot);
  raslam::pipeline::RunOptions options;
  options.mode = raslam::pipeline::Mode::kRaslam;
  ProgramPlugins program = MakePlugins(drop_stage, fixes);
  raslam::pipeline::Slam slam(options, std::move(program.plugins));
  RunFrames(simulator, arm, blind, fixes, *program.fix_term, slam);
  Result result = Score(simulator.ground_truth(), slam.Summary().laser_trajectory);
  if (program.region) result.dropped = program.region->dropped();
  return result;
}

}  // namespace

int main() try {
  std::printf("mode raslam on the simulated building, with odometry (3 %% long, 1 deg/m drift):\n");
  std::printf("%-40s %13s %13s %15s %15s\n", "", "relation (m)", "absolute (m)", "blind: max (m)", "points dropped");
  const struct {
    const char* name;
    bool arm, drop, blind, fixes;
  } runs[] = {{"plain", false, false, false, false},
              {"an arm in view", true, false, false, false},
              {"an arm in view, the drop stage", true, true, false, false},
              {"... and the laser blinded for 40 s", true, true, true, false},
              {"... and position fixes (1 Hz, 2 cm)", true, true, true, true}};
  for (const auto& run : runs) {
    const Result r = RunOnce(run.arm, run.drop, run.blind, run.fixes);
    std::printf("%-40s %13.4f %13.4f %15.4f %15zu\n", run.name, r.relation_error_meters, r.absolute_error_meters,
                r.blind_max_error_meters, r.dropped);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
