// raslam — the command-line tool: run SLAM on a log, evaluate a trajectory, run the demo.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "json_writer.hpp"
#include "optimize_command.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/eval/absolute_trajectory_error.hpp"
#include "raslam/eval/relation_metric.hpp"
#include "raslam/io/atomic_file.hpp"
#include "raslam/io/carmen_reader.hpp"
#include "raslam/io/pcd_directory_reader.hpp"
#include "raslam/io/staged_outputs.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "raslam/io/victoria_park_reader.hpp"
#include "raslam/map_io/landmarks_csv.hpp"
#include "raslam/map_io/octomap_bt.hpp"
#include "raslam/pipeline/config.hpp"
#include "raslam/pipeline/outputs.hpp"
#include "raslam/pipeline/runner.hpp"
#include "raslam/sim/simulator.hpp"
#include "simulate_command.hpp"

namespace raslam::tool {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  raslam run LOG --out DIR [--format carmen|victoria-park|pcd] [--mode icp|icp+grid|raslam|raslam+lc] "
    "[--no-odometry]\n"
    "             [--config FILE] [--max-scans N] [--quiet] [--scan-times]\n"
    "      LOG is a CARMEN log (--format carmen, the default), the Victoria Park folder, or a folder of\n"
    "      PCD scans (--format pcd: times from times.txt, else from the file names; odometry.tum if there);\n"
    "      --max-scans N reads only the first N scans; --scan-times also writes scan_times.csv (each\n"
    "      scan's wall seconds, whole and per stage)\n"
    "  raslam run LOG --out DIR --mode localize --map MAP_DIR [--start X,Y,THETA] [--no-odometry] [--config FILE]\n"
    "      localizes against the map.bt a run wrote to MAP_DIR, without changing it; without --start\n"
    "      (metres, metres, radians, in the map's frame) the pose is searched for in the whole map\n"
    "  raslam run LOG --out DIR --resume MAP_DIR [--start X,Y,THETA] [--mode icp|icp+grid|raslam] [...]\n"
    "      goes on mapping in the map.bt (and landmarks.csv) a run wrote to MAP_DIR, with its options.yaml\n"
    "      unless --config is given; the new scans join the map once their pose in it is known\n"
    "  raslam eval RELATIONS TRAJECTORY [--json]\n"
    "  raslam eval --gps GPS_FILE TRAJECTORY [--json] [--residual-gate-rounds N]    (Victoria Park aa3_gpsx.txt[.gz]; "
    "0 rounds: the speed gate alone)\n"
    "  raslam demo [--out DIR] [--world building|park] [--mode icp|icp+grid|raslam|raslam+lc] [--no-odometry] "
    "[--config FILE]\n"
    "  raslam config --defaults\n";

void PrintUsage(std::FILE* out) {
  std::fputs(kUsage, out);
  std::fputs(kOptimizeUsage, out);
  std::fputs(kSimulateUsage, out);
}

/// A command line the tool cannot make sense of (exit status 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Command-line arguments after the command: positionals and --flags (with or without a value).
class Args {
 public:
  Args(int argc, char** argv, int first, const std::vector<std::string>& valued,
       const std::vector<std::string>& switches) {
    for (int i = first; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg.rfind("--", 0) != 0) {
        positionals_.push_back(arg);
      } else if (std::find(valued.begin(), valued.end(), arg) != valued.end()) {
        if (i + 1 >= argc) throw UsageError(arg + " needs a value");
        values_.emplace_back(arg, argv[++i]);
      } else if (std::find(switches.begin(), switches.end(), arg) != switches.end()) {
        values_.emplace_back(arg, "");
      } else {
        throw UsageError("unknown option " + arg);
      }
    }
  }
  const std::vector<std::string>& positionals() const { return positionals_; }
  std::optional<std::string> Value(const std::string& flag) const {
    for (const auto& [name, value] : values_)
      if (name == flag) return value;
    return std::nullopt;
  }
  bool Has(const std::string& flag) const { return Value(flag).has_value(); }

 private:
  std::vector<std::string> positionals_;
  std::vector<std::pair<std::string, std::string>> values_;
};

/// Shows scans, log time and the real-time factor on stderr while a run goes, if it is a terminal.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  void Update(const pipeline::RunSummary& summary) {
    if (!enabled_ || summary.frames % 50 != 0) return;
    std::fprintf(stderr, "\r  %zu scans  %.1f s of log  %.1f s wall  %.0fx real time   ", summary.frames,
                 summary.log_duration_seconds, summary.wall_seconds, summary.real_time_factor());
    shown_ = true;
  }
  ~ProgressLine() {
    if (shown_) std::fputc('\n', stderr);
  }

 private:
  bool enabled_;
  bool shown_ = false;
};

/// Throws OutputError when something printed to standard output could not be written (a full
/// disk, a closed pipe, /dev/full).
void CheckStandardOutput() {
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    const int error = errno;
    throw OutputError("standard output", std::string("cannot write: ") + std::strerror(error != 0 ? error : EIO));
  }
}

/// Peak resident set size of this process so far, in MiB.
double PeakRssMebibytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

/// --scan-times: one row per scan, its wall seconds through the pipeline and in each stage.
std::string ScanTimesCsv(const pipeline::FrameTimes& times) {
  std::string csv = "scan,seconds";
  for (const std::string& name : times.stage_names) csv += "," + name + "_seconds";
  csv += "\n";
  const std::size_t stages = times.stage_names.size();
  char number[32];
  for (std::size_t i = 0; i < times.seconds.size(); ++i) {
    csv += std::to_string(i);
    std::snprintf(number, sizeof number, ",%.7f", times.seconds[i]);
    csv += number;
    for (std::size_t k = 0; k < stages; ++k) {
      std::snprintf(number, sizeof number, ",%.7f", times.stage_seconds[i * stages + k]);
      csv += number;
    }
    csv += "\n";
  }
  return csv;
}

void WriteSummaryJson(JsonWriter& json, const pipeline::RunSummary& summary) {
  json.Field("scans", summary.frames)
      .Field("scans_with_odometry", summary.frames_with_odometry)
      .Field("failed_matches", summary.failed_matches)
      .Field("degenerate_matches", summary.degenerate_matches)
      .Field("matches_moving_with_the_robot", summary.matches_moving_with_the_robot)
      .Field("moving_object_points", summary.moving_object_points)
      .Field("landmarks", summary.features ? summary.features->confirmed_count() : 0)
      .Field("landmarks_tentative",
             summary.features ? summary.features->landmarks().size() - summary.features->confirmed_count() : 0)
      .Field("landmark_pairs", summary.features ? summary.features->pair_count() : 0)
      .Field("feature_fusions", summary.features ? summary.features->fusions() : 0)
      .Field("keyframes", summary.loop_closer ? summary.loop_closer->keyframes().size() : 0)
      .Field("loop_candidates", summary.loop_closer ? summary.loop_closer->proposed() : 0)
      .Field("loop_edges", summary.loop_closer ? summary.loop_closer->loop_edges().size() : 0)
      .Field("loop_rejected", summary.loop_closer ? summary.loop_closer->rejected() : 0)
      .Field("loop_rejected_no_match", summary.loop_closer ? summary.loop_closer->rejected_no_match() : 0)
      .Field("loop_rejected_ambiguous", summary.loop_closer ? summary.loop_closer->rejected_ambiguous() : 0)
      .Field("loop_matches_along_a_corridor", summary.loop_closer ? summary.loop_closer->degenerate_loops() : 0)
      .Field("loop_rejected_through_walls", summary.loop_closer ? summary.loop_closer->rejected_through_walls() : 0)
      .Field("loop_rejected_inconsistent", summary.loop_closer ? summary.loop_closer->rejected_inconsistent() : 0)
      .Field("graph_optimizations", summary.loop_closer ? summary.loop_closer->optimizations() : 0)
      .Field("loop_verification_seconds", summary.loop_closer ? summary.loop_closer->verification_seconds() : 0.0)
      .Field("graph_optimization_seconds", summary.loop_closer ? summary.loop_closer->optimization_seconds() : 0.0)
      .Field("corrections_attempted", summary.corrections_attempted)
      .Field("corrections_without_map_match", summary.corrections_without_map_match)
      .Field("median_effective_sample_size", summary.median_effective_sample_size)
      .Field("low_effective_sample_size_updates", summary.low_effective_sample_size_updates)
      .Field("log_duration_seconds", summary.log_duration_seconds)
      .Field("wall_seconds", summary.wall_seconds)
      .Field("real_time_factor", summary.real_time_factor())
      .Field("peak_rss_mebibytes", PeakRssMebibytes());
  const pipeline::InputFaults& f = summary.faults;
  json.BeginObject("input_faults")
      .Field("time_gaps", f.time_gaps)
      .Field("longest_interval_seconds", f.longest_interval_seconds)
      .Field("scans_without_returns", f.scans_without_returns)
      .Field("non_finite_odometry", f.non_finite_odometry)
      .Field("odometry_jumps", f.odometry_jumps)
      .EndObject();
  const pipeline::Latency latency = pipeline::LatencyOf(summary.frame_times);
  json.BeginObject("scan_latency")
      .Field("median_seconds", latency.median_seconds)
      .Field("p99_seconds", latency.p99_seconds)
      .Field("max_seconds", latency.max_seconds)
      .Field("max_scan", latency.max_frame)
      .Field("first_tenth_mean_seconds", latency.first_tenth_mean_seconds)
      .Field("last_tenth_mean_seconds", latency.last_tenth_mean_seconds)
      .Field("last_over_first_tenth", latency.growth())
      .EndObject();
  const pipeline::LoopClosureTimes& lc = summary.loop_closure_times;
  json.BeginObject("loop_closure_steps")
      .Field("candidate_search_seconds", lc.candidate_search_seconds)
      .Field("verification_seconds", lc.verification_seconds)
      .Field("optimization_seconds", lc.optimization_seconds)
      .Field("map_rebuild_seconds", lc.map_rebuild_seconds)
      .Field("path_correction_seconds", lc.path_correction_seconds)
      .Field("map_rebuilds", lc.map_rebuilds)
      .EndObject();
  json.BeginArray("stages");
  for (const StageTiming& t : summary.timings) {
    json.BeginObject().Field("name", t.name).Field("calls", t.calls).Field("seconds", t.total_seconds);
    json.EndObject();
  }
  json.EndArray();
}

void WriteErrorsJson(JsonWriter& json, const char* key, const eval::RelationErrors& e) {
  json.BeginObject(key)
      .Field("relations_used", e.relations_used)
      .Field("relations_missing", e.relations_missing)
      .Field("translation_mean_meters", e.translation_meters.mean)
      .Field("translation_stddev_meters", e.translation_meters.stddev)
      .Field("translation_median_meters", e.translation_median_meters)
      .Field("translation_max_meters", e.translation_max_meters)
      .Field("translation_squared_mean_square_meters", e.translation_squared_square_meters.mean)
      .Field("translation_squared_stddev_square_meters", e.translation_squared_square_meters.stddev)
      .Field("rotation_mean_radians", e.rotation_radians.mean)
      .Field("rotation_stddev_radians", e.rotation_radians.stddev)
      .Field("rotation_squared_mean_square_radians", e.rotation_squared_square_radians.mean)
      .Field("rotation_squared_stddev_square_radians", e.rotation_squared_square_radians.stddev)
      .EndObject();
}

void PrintErrors(const eval::RelationErrors& e) {
  std::printf("relations used %zu, missing %zu\n", e.relations_used, e.relations_missing);
  std::printf("translation  abs %.4f ± %.4f m     squared %.5f ± %.5f m²\n", e.translation_meters.mean,
              e.translation_meters.stddev, e.translation_squared_square_meters.mean,
              e.translation_squared_square_meters.stddev);
  std::printf("rotation     abs %.4f ± %.4f rad (%.3f ± %.3f deg)     squared %.6f ± %.6f rad²\n",
              e.rotation_radians.mean, e.rotation_radians.stddev, e.rotation_radians.mean * 180.0 / M_PI,
              e.rotation_radians.stddev * 180.0 / M_PI, e.rotation_squared_square_radians.mean,
              e.rotation_squared_square_radians.stddev);
}

/// --start X,Y,THETA: three numbers, metres and radians.
Pose2 ParseStart(const std::string& text) {
  double values[3];
  std::size_t position = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = k < 2 ? text.find(',', position) : text.size();
    if (comma == std::string::npos) throw UsageError("--start needs X,Y,THETA, not '" + text + "'");
    const std::string field = text.substr(position, comma - position);
    try {
      std::size_t used = 0;
      values[k] = std::stod(field, &used);
      if (used != field.size() || !std::isfinite(values[k])) throw std::invalid_argument(field);
    } catch (const std::exception&) {
      throw UsageError("--start needs three finite numbers X,Y,THETA, not '" + text + "'");
    }
    position = comma + 1;
  }
  return Pose2(values[0], values[1], values[2]);
}

/// A flag's value that must be a whole number >= `minimum` ("--max-scans needs a count >= 1").
long ParseCount(const std::string& flag, const std::string& text, long minimum) {
  try {
    std::size_t used = 0;
    const long value = std::stol(text, &used);
    if (used == text.size() && value >= minimum) return value;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " needs a count >= " + std::to_string(minimum) + ", not '" + text + "'");
}

pipeline::RunOptions OptionsFrom(const Args& args) {
  pipeline::RunOptions options;
  if (const auto config = args.Value("--config")) {
    options = pipeline::LoadRunOptions(*config);
    try {
      pipeline::ValidateRunOptions(options);  // every option, also those this mode does not use
    } catch (const std::invalid_argument& e) {
      throw InputError(*config, 0, e.what());
    }
  }
  if (const auto mode = args.Value("--mode")) {
    try {
      options.mode = pipeline::ParseMode(*mode);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return options;
}

std::string ReportJson(const std::string& input, const pipeline::RunOptions& options, bool use_odometry,
                       const pipeline::RunSummary& summary, const io::CarmenStats* stats,
                       const eval::RelationErrors* errors, const io::VictoriaParkStats* victoria_park = nullptr,
                       const io::PcdDirectoryStats* pcd = nullptr) {
  JsonWriter json;
  json.BeginObject()
      .Field("input", input)
      .Field("mode", pipeline::ToString(options.mode))
      .Field("odometry", use_odometry);
  WriteSummaryJson(json, summary);
  if (stats != nullptr) {
    json.BeginObject("input_lines")
        .Field("lines", stats->lines)
        .Field("laser_scans", stats->frames)
        .Field("other_laser_scans", stats->other_laser_scans)
        .Field("odometry_messages", stats->odometry_messages)
        .Field("params", stats->params)
        .Field("comments", stats->comments)
        .Field("skipped_unknown", stats->skipped_unknown)
        .Field("time_regressions", stats->time_regressions);
    json.BeginObject("unknown_types");
    for (const auto& [type, count] : stats->unknown_types) json.Field(type.c_str(), count);
    json.EndObject().EndObject();
  }
  if (victoria_park != nullptr) {
    json.BeginObject("victoria_park")
        .Field("scans", victoria_park->frames)
        .Field("tree_detections", victoria_park->detections)
        .Field("odometry_samples", victoria_park->odometry_samples)
        .Field("scans_before_odometry", victoria_park->frames_before_odometry)
        .Field("scans_after_odometry", victoria_park->frames_after_odometry)
        .Field("time_offset_seconds", victoria_park->time_offset_seconds)
        .Field("odometry_path_meters", victoria_park->odometry_path_meters)
        .EndObject();
  }
  if (pcd != nullptr) {
    json.BeginObject("pcd_directory")
        .Field("scans", pcd->scans)
        .Field("times_from", pcd->times_from_file ? "times.txt" : "file names")
        .Field("odometry_samples", pcd->odometry_samples)
        .Field("scans_outside_odometry", pcd->frames_outside_odometry)
        .Field("points", pcd->points)
        .Field("points_behind_nearer", pcd->points_behind_nearer)
        .EndObject();
  }
  if (options.mode == pipeline::Mode::kLocalize ||
      summary.localization.frames_tracking + summary.localization.frames_lost > 0) {
    const pipeline::LocalizationSummary& l = summary.localization;
    json.BeginObject("localization")
        .Field("start_given", options.start_map_from_robot.has_value())
        .Field("frames_tracking", l.frames_tracking)
        .Field("frames_lost", l.frames_lost)
        .Field("searches", l.searches)
        .Field("median_map_agreement", l.median_map_agreement);
    json.BeginArray("events");
    for (const pipeline::LocalizationEvent& e : l.events) {
      json.BeginObject()
          .Field("kind", e.kind == pipeline::LocalizationEvent::Kind::kLost ? "lost" : "found")
          .Field("scan", e.frame_index)
          .Field("time_seconds", e.time_seconds)
          .EndObject();
    }
    json.EndArray().EndObject();
  }
  if (errors != nullptr) WriteErrorsJson(json, "relation_errors", *errors);
  json.EndObject();
  return json.str();
}

/// Mode localize: one line on how the belief fared, and one per loss and fix.
void PrintLocalization(const pipeline::RunSummary& summary, double first_time_seconds) {
  const pipeline::LocalizationSummary& l = summary.localization;
  std::printf("localization: %zu scans tracked on the map, %zu lost, %zu global searches, median map agreement %.2f\n",
              l.frames_tracking, l.frames_lost, l.searches, l.median_map_agreement);
  for (const pipeline::LocalizationEvent& e : l.events) {
    std::printf("  %s at scan %zu (%.1f s into the log)\n",
                e.kind == pipeline::LocalizationEvent::Kind::kLost ? "lost" : "found", e.frame_index,
                e.time_seconds - first_time_seconds);
  }
}

// The reader of a run's input, by --format (carmen, victoria-park or pcd).
struct Readers {
  Readers(const std::string& log, const std::string& format, bool use_odometry) {
    if (format == "pcd") {
      io::PcdDirectoryReaderOptions reader_options;
      reader_options.use_odometry = use_odometry;
      pcd = std::make_unique<io::PcdDirectoryReader>(log, reader_options);
    } else if (format == "victoria-park") {
      io::VictoriaParkReaderOptions reader_options;
      reader_options.use_odometry = use_odometry;
      victoria_park = std::make_unique<io::VictoriaParkReader>(log, reader_options);
    } else {
      io::CarmenReaderOptions reader_options;
      reader_options.use_odometry = use_odometry;
      carmen = std::make_unique<io::CarmenReader>(log, reader_options);
    }
  }
  FrameSource& source() {
    return carmen ? static_cast<FrameSource&>(*carmen)
           : pcd  ? static_cast<FrameSource&>(*pcd)
                  : static_cast<FrameSource&>(*victoria_park);
  }
  std::unique_ptr<io::CarmenReader> carmen;
  std::unique_ptr<io::VictoriaParkReader> victoria_park;
  std::unique_ptr<io::PcdDirectoryReader> pcd;
};

// The lines `run` prints after the run: speed, input faults, loop closure.
void PrintRunSummary(const pipeline::RunSummary& summary) {
  std::printf("%zu scans (%zu without a match), %.1f s of log in %.2f s: %.0fx real time\n", summary.frames,
              summary.failed_matches, summary.log_duration_seconds, summary.wall_seconds, summary.real_time_factor());
  if (summary.faults.total() > 0) {
    const pipeline::InputFaults& f = summary.faults;
    std::printf(
        "input faults: %zu time gaps (longest interval %.1f s), %zu scans without returns, "
        "%zu non-finite odometry readings, %zu odometry jumps ignored\n",
        f.time_gaps, f.longest_interval_seconds, f.scans_without_returns, f.non_finite_odometry, f.odometry_jumps);
  }
  if (summary.loop_closer) {
    const loop_closure::LoopCloser& closer = *summary.loop_closer;
    std::printf(
        "loop closure: %zu keyframes, %zu candidates verified, %zu loop edges kept, %zu rejected, "
        "%zu optimizations\n",
        closer.keyframes().size(), closer.proposed(), closer.loop_edges().size(), closer.rejected(),
        closer.optimizations());
  }
}

int Run(const Args& args) {
  if (args.positionals().size() != 1) throw UsageError("run needs exactly one LOG");
  const auto out = args.Value("--out");
  if (!out) throw UsageError("run needs --out DIR");
  const std::string log = args.positionals()[0];
  const std::string format = args.Value("--format").value_or("carmen");
  if (format != "carmen" && format != "victoria-park" && format != "pcd") {
    throw UsageError("unknown --format '" + format + "' (carmen, victoria-park or pcd)");
  }
  std::optional<std::size_t> max_scans;
  if (const auto text = args.Value("--max-scans")) max_scans = ParseCount("--max-scans", *text, 1);
  pipeline::RunOptions options = OptionsFrom(args);
  const bool use_odometry = !args.Has("--no-odometry");
  const bool localize = options.mode == pipeline::Mode::kLocalize;
  const auto resume = args.Value("--resume");
  if (localize != args.Has("--map")) throw UsageError("--map DIR goes with --mode localize, and it needs one");
  if (resume && localize) throw UsageError("--resume continues a map; --mode localize only reads one (--map)");
  if (args.Has("--start") && !localize && !resume) throw UsageError("--start goes with --mode localize or --resume");
  if (resume && !args.Has("--config")) {
    const std::string saved = (std::filesystem::path(*resume) / "options.yaml").string();
    if (std::filesystem::exists(saved)) {
      const pipeline::Mode mode = options.mode;
      options = pipeline::LoadRunOptions(saved);
      options.mode = mode;
    }
  }
  if (const auto start = args.Value("--start")) options.start_map_from_robot = ParseStart(*start);
  pipeline::PriorMap prior_map;
  if (localize || resume) {
    if (format == "victoria-park")
      throw UsageError("--mode localize and --resume need raw scans (--format carmen or pcd)");
    prior_map = pipeline::ReadSavedMap(localize ? *args.Value("--map") : *resume, options,
                                       resume && pipeline::UsesFilter(options.mode));
  }

  Readers readers(log, format, use_odometry);
  if (format == "victoria-park")
    options.grid_enabled = false;  // tree detections only: no raw scans to build a grid from
  FrameSource& whole = readers.source();
  std::optional<FirstFrames> first;
  if (max_scans) first.emplace(whole, *max_scans);
  FrameSource& reader = first ? static_cast<FrameSource&>(*first) : whole;
  io::StagedOutputs outputs(*out);

  pipeline::RunSummary summary;
  {
    ProgressLine progress(!args.Has("--quiet"));
    summary = pipeline::Run(
        reader, options, [&](const Frame&, const pipeline::RunSummary& s) { progress.Update(s); },
        localize || resume ? &prior_map : nullptr);
  }
  pipeline::StageRunOutputs(outputs, summary, options);
  const std::string report = ReportJson(
      log, options, use_odometry, summary, readers.carmen ? &readers.carmen->stats() : nullptr, nullptr,
      readers.victoria_park ? &readers.victoria_park->stats() : nullptr, readers.pcd ? &readers.pcd->stats() : nullptr);
  outputs.Stage("report.json", [&](const std::string& path) { io::WriteFileAtomically(path, report); });
  if (args.Has("--scan-times"))
    outputs.Stage("scan_times.csv",
                  [&](const std::string& path) { io::WriteFileAtomically(path, ScanTimesCsv(summary.frame_times)); });

  PrintRunSummary(summary);
  if ((localize || resume) && !summary.laser_trajectory.empty())
    PrintLocalization(summary, summary.laser_trajectory.front().time_seconds);
  CheckStandardOutput();  // a full stdout fails the run before its outputs land
  outputs.Commit();
  if (localize) {
    std::printf("wrote %s/: trajectory.tum, options.yaml, report.json, map.png (the saved map with this path)\n",
                out->c_str());
  } else {
    std::printf("wrote %s/: trajectory.tum, options.yaml, report.json%s%s%s\n", out->c_str(),
                summary.features ? ", landmarks.csv" : "", summary.loop_closer ? ", graph.g2o" : "",
                summary.grid ? ", map.pgm, map.yaml, map.bt, map.png" : ", map.png");
  }
  return 0;
}

void WriteAbsoluteErrorsJson(JsonWriter& json, const eval::AbsoluteTrajectoryErrors& e) {
  const Pose2& t = e.reference_from_trajectory;
  json.BeginObject("absolute_trajectory_error")
      .Field("fixes", e.fixes)
      .Field("outside_trajectory", e.outside_trajectory)
      .Field("used", e.used)
      .Field("gated", e.gated())
      .Field("gated_by_speed", e.gated_by_speed)
      .Field("gated_by_residual", e.gated_by_residual)
      .Field("aligned", e.aligned)
      .Field("rmse_meters", e.rmse_meters)
      .Field("mean_meters", e.mean_meters)
      .Field("median_meters", e.median_meters)
      .Field("max_meters", e.max_meters);
  json.BeginObject("gps_from_trajectory")
      .Field("x_meters", t.x())
      .Field("y_meters", t.y())
      .Field("theta_radians", t.theta())
      .EndObject()
      .EndObject();
}

/// eval --gps: absolute trajectory error of a TUM trajectory against the Victoria Park GPS.
int EvalGps(const Args& args, const std::string& gps_path) {
  if (args.positionals().size() != 1) throw UsageError("eval --gps GPS_FILE needs one TRAJECTORY");
  std::vector<eval::PositionFix> fixes;
  for (const io::VictoriaParkGpsFix& fix : io::ReadVictoriaParkGps(gps_path)) {
    fixes.push_back({fix.time_seconds, fix.position_meters});
  }
  const auto trajectory = io::ReadTum(args.positionals()[0]);
  eval::AbsoluteTrajectoryOptions ate_options;
  if (const auto rounds = args.Value("--residual-gate-rounds")) {
    ate_options.residual_gate_rounds = static_cast<int>(ParseCount("--residual-gate-rounds", *rounds, 0));
  }
  const eval::AbsoluteTrajectoryErrors e = eval::EvaluateAbsoluteTrajectory(trajectory, fixes, ate_options);
  if (args.Has("--json")) {
    JsonWriter json;
    json.BeginObject();
    WriteAbsoluteErrorsJson(json, e);
    json.EndObject();
    std::fputs(json.str().c_str(), stdout);
  } else {
    std::printf("GPS fixes %zu: used %zu, gated %zu (speed %zu, residual %zu), outside the trajectory %zu\n", e.fixes,
                e.used, e.gated(), e.gated_by_speed, e.gated_by_residual, e.outside_trajectory);
    std::printf("ATE  rmse %.3f m   mean %.3f m   median %.3f m   max %.3f m\n", e.rmse_meters, e.mean_meters,
                e.median_meters, e.max_meters);
    std::printf("gps_from_trajectory  x %.3f m  y %.3f m  theta %.4f rad\n", e.reference_from_trajectory.x(),
                e.reference_from_trajectory.y(), e.reference_from_trajectory.theta());
  }
  if (!e.aligned) {
    std::fprintf(stderr, "raslam: error: fewer than two GPS fixes to align within the trajectory\n");
    return 1;
  }
  return 0;
}

int Eval(const Args& args) {
  if (const auto gps = args.Value("--gps")) return EvalGps(args, *gps);
  if (args.positionals().size() != 2) throw UsageError("eval needs RELATIONS and TRAJECTORY");
  const auto relations = io::ReadRelations(args.positionals()[0]);
  const auto trajectory = io::ReadTum(args.positionals()[1]);
  const eval::RelationErrors errors = eval::EvaluateRelations(relations, trajectory);
  if (args.Has("--json")) {
    JsonWriter json;
    json.BeginObject();
    WriteErrorsJson(json, "relation_errors", errors);
    json.EndObject();
    std::fputs(json.str().c_str(), stdout);
  } else {
    PrintErrors(errors);
  }
  if (errors.relations_used == 0) {
    std::fprintf(stderr, "raslam: error: no relation matched a trajectory timestamp\n");
    return 1;
  }
  return 0;
}

int Demo(const Args& args) {
  if (!args.positionals().empty()) throw UsageError("demo takes no positional argument");
  const std::string out = args.Value("--out").value_or("raslam_demo");
  const bool use_odometry = !args.Has("--no-odometry");
  const pipeline::RunOptions options = OptionsFrom(args);

  const std::string world = args.Value("--world").value_or("building");
  if (world != "building" && world != "park")
    throw UsageError("unknown --world '" + world + "' (worlds: building, park)");
  const bool park = world == "park";
  sim::SimulatorOptions sim_options;
  sim_options.with_odometry = use_odometry;
  sim::Simulator simulator(park ? sim::MakeParkWorld() : sim::MakeDemoWorld(),
                           park ? sim::MakeParkPath() : sim::MakeDemoPath(), sim_options);
  io::StagedOutputs outputs(out);
  Trajectory odometry;  // dead reckoning, to show what the matching adds
  const pipeline::RunSummary summary =
      pipeline::Run(simulator, options, [&](const Frame& frame, const pipeline::RunSummary&) {
        if (frame.odom_from_robot) odometry.push_back({frame.timestamp, frame.time_seconds, *frame.odom_from_robot});
      });
  const auto relations = sim::RelationsFromTruth(simulator.ground_truth());
  const eval::RelationErrors errors = eval::EvaluateRelations(relations, summary.laser_trajectory);

  pipeline::StageRunOutputs(outputs, summary, options);
  outputs.Stage("ground_truth.tum", [&](const std::string& path) { io::WriteTum(path, simulator.ground_truth()); });
  const std::string report = ReportJson("simulated demo world", options, use_odometry, summary, nullptr, &errors);
  outputs.Stage("report.json", [&](const std::string& path) { io::WriteFileAtomically(path, report); });

  std::printf("raslam demo: a simulated %s (noisy laser%s), mode %s\n",
              park ? "park of tree trunks and two walls" : "building of walls and pillars",
              use_odometry ? " and odometry" : ", no odometry", pipeline::ToString(options.mode).c_str());
  std::printf("%zu scans (%zu without a match), %.1f s of simulated time in %.2f s: %.0fx real time\n", summary.frames,
              summary.failed_matches, summary.log_duration_seconds, summary.wall_seconds, summary.real_time_factor());
  std::printf("relation error against the exact ground truth:\n");
  PrintErrors(errors);
  if (!odometry.empty()) {
    const eval::RelationErrors dead_reckoning = eval::EvaluateRelations(relations, odometry);
    std::printf("(odometry alone: translation %.4f m, rotation %.4f rad)\n", dead_reckoning.translation_meters.mean,
                dead_reckoning.rotation_radians.mean);
  }
  CheckStandardOutput();
  outputs.Commit();
  std::printf(
      "outputs in %s/: trajectory.tum, ground_truth.tum, options.yaml, report.json, map.pgm, map.yaml, map.bt, "
      "map.png%s%s\n",
      out.c_str(), summary.features ? ", landmarks.csv" : "", summary.loop_closer ? ", graph.g2o" : "");
  return 0;
}

int Config(const Args& args) {
  if (!args.Has("--defaults")) throw UsageError("config needs --defaults");
  std::fputs(pipeline::ToYaml(pipeline::RunOptions{}).c_str(), stdout);
  return 0;
}

int Dispatch(int argc, char** argv) {
  if (argc < 2) throw UsageError("no command given");
  const std::string command = argv[1];
  if (command == "run")
    return Run(Args(argc, argv, 2,
                    {"--out", "--mode", "--config", "--format", "--map", "--start", "--resume", "--max-scans"},
                    {"--no-odometry", "--quiet", "--scan-times"}));
  if (command == "eval") return Eval(Args(argc, argv, 2, {"--gps", "--residual-gate-rounds"}, {"--json"}));
  if (command == "demo")
    return Demo(Args(argc, argv, 2, {"--out", "--mode", "--config", "--world"}, {"--no-odometry"}));
  if (command == "config") return Config(Args(argc, argv, 2, {}, {"--defaults"}));
  if (command == "optimize") {
    try {
      return OptimizeCommand(argc, argv, 2);
    } catch (const OptimizeUsageError& e) {
      throw UsageError(e.what());
    }
  }
  if (command == "simulate") {
    try {
      return SimulateCommand(argc, argv, 2);
    } catch (const SimulateUsageError& e) {
      throw UsageError(e.what());
    }
  }
  if (command == "--help" || command == "-h" || command == "help") {
    PrintUsage(stdout);
    return 0;
  }
  throw UsageError("unknown command '" + command + "'");
}

}  // namespace
}  // namespace raslam::tool

int main(int argc, char** argv) {
  try {
    const int status = raslam::tool::Dispatch(argc, argv);
    raslam::tool::CheckStandardOutput();
    return status;
  } catch (const raslam::tool::UsageError& e) {
    std::fprintf(stderr, "raslam: usage error: %s\n", e.what());
    raslam::tool::PrintUsage(stderr);
    return 2;
  } catch (const std::exception& e) {
    // InputError and OutputError read "FILE:LINE: what happened"; option errors name the field.
    std::fprintf(stderr, "raslam: error: %s\n", e.what());
    return 1;
  }
}
