// raslam simulate: a simulated log with exact truth, from the world families of sim/.
#include "simulate_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/atomic_file.hpp"
#include "raslam/io/carmen_writer.hpp"
#include "raslam/io/staged_outputs.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/sim/simulator.hpp"
#include "raslam/sim/world_family.hpp"

namespace raslam::tool {

const char* const kSimulateUsage =
    "  raslam simulate --world office|park|campus --out DIR [--seed N] [--width-m W] [--height-m H] [--laps N]\n"
    "             [--beams N] [--range-m R] [--rate-hz F] [--speed-mps V] [--turn-rate-radps W]\n"
    "             [--translation-scale E] [--rotation-scale E] [--drift-deg-per-m D] [--bias-change-at-m M]\n"
    "             [--translation-scale-after E] [--rotation-scale-after E] [--drift-deg-per-m-after D]\n"
    "             [--slips-per-100m K] [--range-noise-m S] [--range-noise-fraction F] [--short-returns P]\n"
    "             [--dropouts P] [--jitter-s S] [--walkers N]\n"
    "      writes DIR/log.clf (CARMEN ROBOTLASER1, for raslam run), truth.tum, relations.txt (for raslam eval),\n"
    "      world.txt; the laser spans 180 degrees; scale errors are fractions (0.01: 1 % too long)\n";

namespace {

constexpr double kDegree = M_PI / 180.0;

class Flags {
 public:
  Flags(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i) {
      const std::string flag = argv[i];
      if (flag.rfind("--", 0) != 0) throw SimulateUsageError("simulate takes no positional argument ('" + flag + "')");
      if (i + 1 >= argc) throw SimulateUsageError(flag + " needs a value");
      if (!values_.emplace(flag, argv[++i]).second) throw SimulateUsageError(flag + " given twice");
    }
  }

  std::string Text(const std::string& flag, const std::string& fallback) {
    used_.push_back(flag);
    const auto found = values_.find(flag);
    return found == values_.end() ? fallback : found->second;
  }

  /// The flag's number, `fallback` when absent; must lie in [minimum, maximum].
  double Number(const std::string& flag, double fallback, double minimum, double maximum) {
    const std::string text = Text(flag, "");
    if (text.empty()) return fallback;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || !std::isfinite(value) || value < minimum || value > maximum) {
      throw SimulateUsageError(flag + " needs a number in [" + Format(minimum) + ", " + Format(maximum) + "], not '" +
                               text + "'");
    }
    return value;
  }

  long Count(const std::string& flag, long fallback, long minimum, long maximum) {
    const double value =
        Number(flag, static_cast<double>(fallback), static_cast<double>(minimum), static_cast<double>(maximum));
    if (value != std::floor(value)) throw SimulateUsageError(flag + " needs a whole number");
    return static_cast<long>(value);
  }

  /// Throws for a flag no one asked for.
  void CheckAllKnown() const {
    for (const auto& [flag, value] : values_) {
      if (std::find(used_.begin(), used_.end(), flag) == used_.end())
        throw SimulateUsageError("unknown option " + flag);
    }
  }

 private:
  static std::string Format(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
  }

  std::map<std::string, std::string> values_;
  std::vector<std::string> used_;
};

sim::WorldKind ParseKind(const std::string& text) {
  if (text == "office") return sim::WorldKind::kOffice;
  if (text == "park") return sim::WorldKind::kPark;
  if (text == "campus") return sim::WorldKind::kCampus;
  throw SimulateUsageError(text.empty() ? "simulate needs --world office|park|campus"
                                        : "unknown --world '" + text + "' (office, park or campus)");
}

// A 180-degree laser of `beams` beams from -90 degrees, spaced as CARMEN's FLASER spaces them.
void SetBeams(long beams, sim::LaserModelOptions* laser) {
  laser->beam_count = static_cast<int>(beams);
  laser->angle_min_radians = -M_PI / 2.0;
  laser->angle_increment_radians =
      beams % 2 == 1 ? M_PI / static_cast<double>(beams - 1) : M_PI / static_cast<double>(beams);
}

sim::OdometryBias ParseBias(Flags& flags, const std::string& suffix) {
  sim::OdometryBias bias;
  bias.translation_scale_error = flags.Number("--translation-scale" + suffix, 0.0, -0.5, 0.5);
  bias.rotation_scale_error = flags.Number("--rotation-scale" + suffix, 0.0, -0.5, 0.5);
  bias.heading_drift_radians_per_meter = kDegree * flags.Number("--drift-deg-per-m" + suffix, 0.0, -10.0, 10.0);
  return bias;
}

sim::WorldSpec ParseWorldSpec(Flags& flags) {
  sim::WorldSpec spec;
  spec.kind = ParseKind(flags.Text("--world", ""));
  spec.seed = static_cast<std::uint32_t>(flags.Count("--seed", 1, 0, 4294967295L));
  spec.width_meters = flags.Number("--width-m", spec.width_meters, 1.0, 1000.0);
  spec.height_meters = flags.Number("--height-m", spec.height_meters, 1.0, 1000.0);
  spec.laps = static_cast<int>(flags.Count("--laps", spec.laps, 2, 20));
  return spec;
}

sim::SimulatorOptions ParseRobot(Flags& flags, std::uint32_t seed) {
  sim::SimulatorOptions robot;
  robot.seed = seed;
  SetBeams(flags.Count("--beams", 180, 2, 4000), &robot.laser);
  robot.laser.max_range_meters = flags.Number("--range-m", 30.0, 1.0, 500.0);
  robot.laser.no_return_range_meters = robot.laser.max_range_meters;
  robot.scan_period_seconds = 1.0 / flags.Number("--rate-hz", 5.0, 0.5, 100.0);
  robot.speed_meters_per_second = flags.Number("--speed-mps", robot.speed_meters_per_second, 0.05, 5.0);
  robot.turn_rate_radians_per_second = flags.Number("--turn-rate-radps", robot.turn_rate_radians_per_second, 0.05, 5.0);
  robot.odometry.bias = ParseBias(flags, "");
  robot.odometry.bias_change_after_meters =
      flags.Number("--bias-change-at-m", std::numeric_limits<double>::infinity(), 0.0, 1e9);
  robot.odometry.bias_after_change = ParseBias(flags, "-after");
  robot.odometry.slips_per_100_meters = flags.Number("--slips-per-100m", 0.0, 0.0, 100.0);
  robot.laser.range_noise_stddev_meters =
      flags.Number("--range-noise-m", robot.laser.range_noise_stddev_meters, 0.0, 1.0);
  robot.laser.range_noise_fraction_of_range = flags.Number("--range-noise-fraction", 0.0, 0.0, 0.1);
  robot.laser.short_return_probability = flags.Number("--short-returns", 0.0, 0.0, 1.0);
  robot.laser.dropout_probability = flags.Number("--dropouts", robot.laser.dropout_probability, 0.0, 1.0);
  robot.scan_period_jitter_stddev_seconds = flags.Number("--jitter-s", 0.0, 0.0, 1.0);
  return robot;
}

// The world of `spec` with `walkers` people walking its route; a spec MakeWorld rejects is a
// usage error.
sim::GeneratedWorld MakePopulatedWorld(const sim::WorldSpec& spec, long walkers) {
  sim::GeneratedWorld generated;
  try {
    generated = sim::MakeWorld(spec);
  } catch (const std::invalid_argument& e) {
    throw SimulateUsageError(e.what());
  }
  generated.world.walkers = sim::MakeWalkersAlong(generated.route, static_cast<int>(walkers), spec.seed);
  return generated;
}

// Runs the simulator to its end, writing log.clf into `outputs` (committed as a file, the
// outputs not yet); returns the odometry of every frame.
Trajectory WriteLog(sim::Simulator& simulator, double max_range_meters, io::StagedOutputs& outputs) {
  io::CarmenLogWriter log(outputs.Stage("log.clf"), max_range_meters);
  Trajectory odometry;
  Frame frame;
  while (simulator.Next(frame)) {
    log.Write(frame);
    odometry.push_back({frame.timestamp, frame.time_seconds, *frame.odom_from_robot});
  }
  log.Commit();
  return odometry;
}

// The world and the robot, with the odometry's bias: world.txt's first part.
std::string DescribeRobot(const sim::GeneratedWorld& generated, const sim::SimulatorOptions& robot,
                          const Trajectory& truth) {
  const double seconds = truth.back().time_seconds - truth.front().time_seconds;
  char text[1024];
  std::snprintf(text, sizeof text,
                "%s\n"
                "robot: %zu scans over %.1f s (%.1f Hz, %.2f m/s, turns %.2f rad/s); laser %d beams over 180 deg, "
                "%.0f m range, noise %.3f m + %.2f %% of the range, %.1f %% dropouts, %.1f %% short returns, "
                "stamp jitter %.3f s; %zu walkers\n"
                "odometry: scale %+.2f %% translation, %+.2f %% rotation, drift %+.3f deg/m",
                generated.description.c_str(), truth.size(), seconds, 1.0 / robot.scan_period_seconds,
                robot.speed_meters_per_second, robot.turn_rate_radians_per_second, robot.laser.beam_count,
                robot.laser.max_range_meters, robot.laser.range_noise_stddev_meters,
                100.0 * robot.laser.range_noise_fraction_of_range, 100.0 * robot.laser.dropout_probability,
                100.0 * robot.laser.short_return_probability, robot.scan_period_jitter_stddev_seconds,
                generated.world.walkers.size(), 100.0 * robot.odometry.bias.translation_scale_error,
                100.0 * robot.odometry.bias.rotation_scale_error,
                robot.odometry.bias.heading_drift_radians_per_meter / kDegree);
  std::string summary = text;
  if (std::isfinite(robot.odometry.bias_change_after_meters)) {
    std::snprintf(text, sizeof text, "; after %.0f m: %+.2f %%, %+.2f %%, %+.3f deg/m",
                  robot.odometry.bias_change_after_meters,
                  100.0 * robot.odometry.bias_after_change.translation_scale_error,
                  100.0 * robot.odometry.bias_after_change.rotation_scale_error,
                  robot.odometry.bias_after_change.heading_drift_radians_per_meter / kDegree);
    summary += text;
  }
  return summary;
}

// The slips, the relations and the dead reckoning's errors against them: world.txt's rest.
std::string DescribeOdometryErrors(const sim::SimulatorOptions& robot, const std::vector<Relation>& relations,
                                   const Trajectory& odometry, const Trajectory& truth) {
  const eval::RelationErrors dead_reckoning = eval::EvaluateRelations(relations, odometry);
  const Pose2 drift = Between(truth.back().pose, odometry.back().pose);
  char text[1024];
  std::snprintf(text, sizeof text,
                "; %.1f slips per 100 m\n"
                "relations: %zu (%zu of them revisits at least 60 s apart within 2.5 m)\n"
                "dead reckoning: relation error %.4f m, %.4f rad; ends %.2f m and %.1f deg off\n",
                robot.odometry.slips_per_100_meters, relations.size(),
                static_cast<std::size_t>(std::count_if(relations.begin(), relations.end(),
                                                       [](const Relation& r) {
                                                         return std::stod(r.timestamp2) - std::stod(r.timestamp1) >=
                                                                sim::RelationSpec{}.loop_min_seconds;
                                                       })),
                dead_reckoning.translation_meters.mean, dead_reckoning.rotation_radians.mean,
                drift.translation().norm(), std::abs(drift.theta()) / kDegree);
  return text;
}

}  // namespace

int SimulateCommand(int argc, char** argv, int first) {
  Flags flags(argc, argv, first);
  const std::string out = flags.Text("--out", "");
  if (out.empty()) throw SimulateUsageError("simulate needs --out DIR");
  const sim::WorldSpec spec = ParseWorldSpec(flags);
  const sim::SimulatorOptions robot = ParseRobot(flags, spec.seed);
  const long walkers = flags.Count("--walkers", 0, 0, 200);
  flags.CheckAllKnown();

  const sim::GeneratedWorld generated = MakePopulatedWorld(spec, walkers);
  sim::Simulator simulator(generated.world, generated.route, robot);
  io::StagedOutputs outputs(out);
  const Trajectory odometry = WriteLog(simulator, robot.laser.max_range_meters, outputs);
  const Trajectory& truth = simulator.ground_truth();
  const std::vector<Relation> relations = sim::RelationsBySeconds(truth);
  const std::string summary =
      DescribeRobot(generated, robot, truth) + DescribeOdometryErrors(robot, relations, odometry, truth);

  outputs.Stage("truth.tum", [&](const std::string& path) { io::WriteTum(path, truth); });
  outputs.Stage("relations.txt", [&](const std::string& path) { io::WriteRelations(path, relations); });
  outputs.Stage("world.txt", [&](const std::string& path) { io::WriteFileAtomically(path, summary); });
  outputs.Commit();
  std::fputs(summary.c_str(), stdout);
  std::printf("outputs in %s/: log.clf, truth.tum, relations.txt, world.txt\n", out.c_str());
  return 0;
}

}  // namespace raslam::tool
