#include "raslam/io/carmen_reader.hpp"

#include <zlib.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/io/line_reader.hpp"
#include "text_fields.hpp"

namespace raslam::io {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr long long kMaxReadings = 100000;

using internal::IsSpace;

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  std::array<char, 256> buffer;
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer.data(), buffer.size(), format, args);
  va_end(args);
  return buffer.data();
}

// Reads a gzip or plain text file line by line through zlib.

enum class NumberStatus { kOk, kNotANumber, kNotFinite, kOutOfRange };

// Locale-independent and exact: the whole token must be the number.
NumberStatus ParseNumber(std::string_view token, double* value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+' && end - begin > 1 && begin[1] != '-' && begin[1] != '+') {
    ++begin;
  }
  const auto [last, error] = std::from_chars(begin, end, *value, std::chars_format::general);
  if (error == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (error != std::errc() || last != end) return NumberStatus::kNotANumber;
  if (!std::isfinite(*value)) return NumberStatus::kNotFinite;
  return NumberStatus::kOk;
}

// The tokens of one message line, with what is needed to report an error in it.
class Fields {
 public:
  Fields(const std::string& path, std::size_t line, const std::vector<std::string_view>& tokens)
      : path_(path), line_(line), tokens_(tokens) {}

  std::size_t size() const { return tokens_.size(); }
  std::string_view operator[](std::size_t i) const { return tokens_[i]; }

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(path_, line_, std::string(tokens_[0]) + ": " + message);
  }

  /// Field i as a finite number; `what` names it in the error (printf-style with `index`).
  double Number(std::size_t i, const char* what, long long index = -1) const {
    double value = 0.0;
    const NumberStatus status = ParseNumber(tokens_[i], &value);
    if (status == NumberStatus::kOk) return value;
    std::string name = index < 0 ? what : Format("%s %lld", what, index);
    const std::string token(tokens_[i]);
    switch (status) {
      case NumberStatus::kNotFinite:
        Fail(name + " is not finite: '" + token + "'");
      case NumberStatus::kOutOfRange:
        Fail(name + " is out of range: '" + token + "'");
      default:
        Fail(name + " is not a number: '" + token + "'");
    }
  }

  /// Field i as a count of readings, 0 ... kMaxReadings.
  long long Count(std::size_t i, const char* what) const {
    const std::string_view token = tokens_[i];
    long long value = 0;
    const auto [last, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error != std::errc() || last != token.data() + token.size()) {
      Fail(std::string(what) + " is not an integer: '" + std::string(token) + "'");
    }
    if (value < 0) Fail(Format("negative %s %lld", what, value));
    if (value > kMaxReadings) {
      Fail(Format("%s %lld is absurd (more than %lld)", what, value, kMaxReadings));
    }
    return value;
  }

  Pose2 PoseAt(std::size_t i, const char* x, const char* y, const char* theta) const {
    return {Number(i, x), Number(i + 1, y), Number(i + 2, theta)};
  }

  /// An odometry pose: like PoseAt, but "nan" or "inf" in any of its fields gives a pose of NaNs
  /// (a failed odometry reading, which the pipeline ignores) instead of an error.
  Pose2 OdometryPoseAt(std::size_t i, const char* x, const char* y, const char* theta) const {
    for (std::size_t k = i; k < i + 3; ++k) {
      double value = 0.0;
      if (ParseNumber(tokens_[k], &value) == NumberStatus::kNotFinite) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        return {nan, nan, nan};
      }
    }
    return PoseAt(i, x, y, theta);
  }

  /// n ranges from field `first`; each must be a number >= 0.
  void Ranges(std::size_t first, long long n, std::vector<float>* ranges) const {
    ranges->resize(static_cast<std::size_t>(n));
    for (long long k = 0; k < n; ++k) {
      const double range = Number(first + static_cast<std::size_t>(k), "range", k);
      if (range < 0.0) {
        Fail("negative range " + std::string(tokens_[first + static_cast<std::size_t>(k)]) + " at beam " +
             std::to_string(k));
      }
      (*ranges)[static_cast<std::size_t>(k)] = static_cast<float>(range);
    }
  }

 private:
  const std::string& path_;
  std::size_t line_;
  const std::vector<std::string_view>& tokens_;
};

// FLASER/RLASER beams span 180 degrees from -90 degrees (see the header).
double FlaserIncrement(long long n) {
  if (n < 2) return 0.0;
  if (n == 180) return kPi / 180.0;
  if (n % 2 == 1) return kPi / static_cast<double>(n - 1);
  return kPi / static_cast<double>(n);
}

}  // namespace

class CarmenReader::Impl {
 public:
  Impl(const std::string& path, const CarmenReaderOptions& options, CarmenStats& stats)
      : path_(path), options_(options), stats_(stats), reader_(path, options.max_line_bytes) {}

  bool Next(Frame& frame) {
    if (finished_) return false;
    while (reader_.ReadLine()) {
      ++stats_.lines;
      Tokenize(reader_.line());
      if (ParseLine(frame)) return true;
    }
    finished_ = true;
    if (reader_.line_number() == 0) throw InputError(path_, 0, "empty file");
    if (stats_.frames == 0) {
      throw InputError(path_, 0, Format("no laser scans of laser %d", options_.laser_id));
    }
    return false;
  }

 private:
  struct LaserClock {
    bool seen = false;
    double previous_seconds = 0.0;
    double latest_seconds = 0.0;
    std::string latest_text;
  };

  void Tokenize(const std::string& line) { internal::SplitFields(line, &tokens_); }

  // Returns true when the line became `frame`.
  bool ParseLine(Frame& frame) {
    if (tokens_.empty() || tokens_[0][0] == '#') {
      ++stats_.comments;
      return false;
    }
    const Fields fields(path_, reader_.line_number(), tokens_);
    const std::string_view name = tokens_[0];
    if (name == "FLASER") return ParseFlaser(fields, 1, frame);
    if (name == "RLASER") return ParseFlaser(fields, 2, frame);
    if (name == "ODOM") {
      ParseOdom(fields);
      return false;
    }
    if (name == "PARAM") {
      ParseParam(fields);
      return false;
    }
    if (name == "ROBOTLASER1") return ParseLaser(fields, 1, true, frame);
    if (name == "ROBOTLASER2") return ParseLaser(fields, 2, true, frame);
    if (name.size() == 9 && name.substr(0, 8) == "RAWLASER" && name[8] >= '1' && name[8] <= '4') {
      return ParseLaser(fields, name[8] - '0', false, frame);
    }
    ++stats_.skipped_unknown;
    ++stats_.unknown_types[std::string(name)];
    return false;
  }

  // FLASER/RLASER n r_0 ... r_(n-1) x y theta odom_x odom_y odom_theta ipc_timestamp host logger
  bool ParseFlaser(const Fields& fields, int laser_id, Frame& frame) {
    if (fields.size() < 2) fields.Fail("missing beam count");
    const long long n = fields.Count(1, "beam count");
    const std::size_t expected = 2 + static_cast<std::size_t>(n) + 9;
    if (fields.size() != expected) {
      fields.Fail(Format("expected %zu fields for %lld beams, found %zu", expected, n, fields.size()));
    }
    const bool emit = laser_id == options_.laser_id;
    std::vector<float>& ranges = emit ? scan_.ranges_meters : scratch_ranges_;
    fields.Ranges(2, n, &ranges);
    const std::size_t pose = 2 + static_cast<std::size_t>(n);
    fields.PoseAt(pose, "x", "y", "theta");  // the laser pose: checked, the mounting is the PARAM's
    std::optional<Pose2> odom_from_robot;
    if (options_.use_odometry) {
      odom_from_robot = fields.OdometryPoseAt(pose + 3, "odom_x", "odom_y", "odom_theta");
    }
    const double time_seconds = CheckTime(fields, laser_id, pose + 6);
    fields.Number(pose + 8, "logger_timestamp");
    if (!emit) {
      ++stats_.other_laser_scans;
      return false;
    }
    scan_.angle_min_radians = -kPi / 2.0;
    scan_.angle_increment_radians = FlaserIncrement(n);
    scan_.no_return_range_meters = options_.no_return_range_meters;
    Emit(fields[pose + 6], time_seconds, Mounting(laser_id), odom_from_robot, frame);
    return true;
  }

  // ROBOTLASERk / RAWLASERk laser_type start_angle field_of_view angular_resolution maximum_range
  //   accuracy remission_mode num_readings [ranges] num_remissions [remissions] TRAILER, where
  // TRAILER = laser_pose(3) robot_pose(3) tv rv forward_safety_dist side_safety_dist turn_axis
  //   ipc_timestamp host logger (ROBOTLASER), or ipc_timestamp host logger (RAWLASER).
  bool ParseLaser(const Fields& fields, int laser_id, bool robot_laser, Frame& frame) {
    const std::size_t trailer = robot_laser ? 14 : 3;
    if (fields.size() < 9) {
      fields.Fail(Format("expected at least %zu fields, found %zu", 10 + trailer, fields.size()));
    }
    fields.Number(1, "laser_type");
    const double start_angle = fields.Number(2, "start_angle");
    fields.Number(3, "field_of_view");
    const double resolution = fields.Number(4, "angular_resolution");
    const double maximum_range = fields.Number(5, "maximum_range");
    fields.Number(6, "accuracy");
    fields.Number(7, "remission_mode");
    const long long n = fields.Count(8, "num_readings");
    const std::size_t remissions_at = 9 + static_cast<std::size_t>(n);
    if (fields.size() < remissions_at + 1 + trailer) {
      fields.Fail(Format("expected at least %zu fields for %lld readings, found %zu", remissions_at + 1 + trailer, n,
                         fields.size()));
    }
    const long long m = fields.Count(remissions_at, "num_remissions");
    const std::size_t expected = remissions_at + 1 + static_cast<std::size_t>(m) + trailer;
    if (fields.size() != expected) {
      fields.Fail(Format("expected %zu fields for %lld readings and %lld remissions, found %zu", expected, n, m,
                         fields.size()));
    }
    const bool emit = laser_id == options_.laser_id;
    std::vector<float>& ranges = emit ? scan_.ranges_meters : scratch_ranges_;
    fields.Ranges(9, n, &ranges);
    for (long long k = 0; k < m; ++k) {
      fields.Number(remissions_at + 1 + static_cast<std::size_t>(k), "remission", k);
    }
    std::size_t i = expected - trailer;
    Pose2 robot_from_laser = Mounting(laser_id);
    std::optional<Pose2> odom_from_robot;
    if (robot_laser) {
      const Pose2 laser_pose = fields.PoseAt(i, "laser_pose_x", "laser_pose_y", "laser_pose_theta");
      const Pose2 robot_pose = fields.PoseAt(i + 3, "robot_pose_x", "robot_pose_y", "robot_pose_theta");
      fields.Number(i + 6, "laser_tv");
      fields.Number(i + 7, "laser_rv");
      fields.Number(i + 8, "forward_safety_dist");
      fields.Number(i + 9, "side_safety_dist");
      fields.Number(i + 10, "turn_axis");
      robot_from_laser = Between(robot_pose, laser_pose);
      if (options_.use_odometry) odom_from_robot = robot_pose;
      i += 11;
    } else if (options_.use_odometry) {
      odom_from_robot = latest_odom_from_robot_;
    }
    const double time_seconds = CheckTime(fields, laser_id, i);
    fields.Number(i + 2, "logger_timestamp");
    if (!emit) {
      ++stats_.other_laser_scans;
      return false;
    }
    scan_.angle_min_radians = start_angle;
    scan_.angle_increment_radians = resolution;
    scan_.no_return_range_meters = maximum_range > 0.0 ? maximum_range : options_.no_return_range_meters;
    Emit(fields[i], time_seconds, robot_from_laser, odom_from_robot, frame);
    return true;
  }

  // ODOM x y theta tv rv accel ipc_timestamp host logger
  void ParseOdom(const Fields& fields) {
    ++stats_.odometry_messages;
    if (!options_.use_odometry) return;
    if (fields.size() != 10) fields.Fail(Format("expected 10 fields, found %zu", fields.size()));
    const Pose2 pose = fields.OdometryPoseAt(1, "x", "y", "theta");
    fields.Number(4, "tv");
    fields.Number(5, "rv");
    fields.Number(6, "accel");
    fields.Number(7, "ipc_timestamp");
    fields.Number(9, "logger_timestamp");
    latest_odom_from_robot_ = pose;
  }

  // PARAM name value [ipc_timestamp] [host logger]; only the laser offsets are interpreted.
  void ParseParam(const Fields& fields) {
    ++stats_.params;
    if (fields.size() < 3) {
      fields.Fail(Format("expected a name and a value, found %zu fields", fields.size()));
    }
    if (fields[1] == "robot_frontlaser_offset") {
      front_offset_meters_ = fields.Number(2, "robot_frontlaser_offset");
    } else if (fields[1] == "robot_rearlaser_offset") {
      rear_offset_meters_ = fields.Number(2, "robot_rearlaser_offset");
    }
  }

  Pose2 Mounting(int laser_id) const {
    if (laser_id == 1) return {front_offset_meters_, 0.0, 0.0};
    if (laser_id == 2) return {-rear_offset_meters_, 0.0, kPi};  // robot_laser.c: along its heading
    return {};
  }

  // The ipc_timestamp at field i, checked against the latest one of the same laser so far.
  double CheckTime(const Fields& fields, int laser_id, std::size_t i) {
    const double t = fields.Number(i, "ipc_timestamp");
    LaserClock& clock = clocks_[static_cast<std::size_t>(laser_id)];
    if (clock.seen) {
      if (clock.latest_seconds - t > options_.max_time_regression_seconds) {
        fields.Fail("time goes backwards: " + std::string(fields[i]) + " after " + clock.latest_text);
      }
      if (t < clock.previous_seconds) ++stats_.time_regressions;
    }
    if (!clock.seen || t > clock.latest_seconds) {
      clock.latest_seconds = t;
      clock.latest_text.assign(fields[i]);
    }
    clock.seen = true;
    clock.previous_seconds = t;
    return t;
  }

  void Emit(std::string_view timestamp, double time_seconds, const Pose2& robot_from_laser,
            const std::optional<Pose2>& odom_from_robot, Frame& frame) {
    Frame fresh;
    fresh.index = stats_.frames;
    fresh.timestamp.assign(timestamp);
    fresh.time_seconds = time_seconds;
    fresh.scan = std::move(scan_);
    fresh.robot_from_laser = robot_from_laser;
    fresh.odom_from_robot = odom_from_robot;
    frame = std::move(fresh);
    scan_ = LaserScan();
    ++stats_.frames;
  }

  const std::string& path_;
  const CarmenReaderOptions& options_;
  CarmenStats& stats_;
  LineReader reader_;
  std::vector<std::string_view> tokens_;
  LaserScan scan_;                     // the scan being parsed for the next frame
  std::vector<float> scratch_ranges_;  // ranges of other lasers' scans, checked and dropped
  std::array<LaserClock, 5> clocks_;   // by laser id 1 ... 4
  std::optional<Pose2> latest_odom_from_robot_;
  double front_offset_meters_ = 0.0;
  double rear_offset_meters_ = 0.0;
  bool finished_ = false;
};

CarmenReader::CarmenReader(std::string path, CarmenReaderOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  if (options_.laser_id < 1 || options_.laser_id > 4) {
    throw std::invalid_argument("CarmenReaderOptions.laser_id must be 1, 2, 3 or 4, not " +
                                std::to_string(options_.laser_id));
  }
  if (!(options_.no_return_range_meters > 0.0)) {
    throw std::invalid_argument("CarmenReaderOptions.no_return_range_meters must be > 0");
  }
  if (!(options_.max_time_regression_seconds >= 0.0)) {
    throw std::invalid_argument("CarmenReaderOptions.max_time_regression_seconds must be >= 0");
  }
  if (options_.max_line_bytes == 0) {
    throw std::invalid_argument("CarmenReaderOptions.max_line_bytes must be > 0");
  }
  impl_ = std::make_unique<Impl>(path_, options_, stats_);
}

CarmenReader::~CarmenReader() = default;

bool CarmenReader::Next(Frame& frame) { return impl_->Next(frame); }

}  // namespace raslam::io
