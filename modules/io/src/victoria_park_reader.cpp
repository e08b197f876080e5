#include "raslam/io/victoria_park_reader.hpp"

#include <zlib.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "raslam/core/errors.hpp"
#include "raslam/io/line_reader.hpp"
#include "text_fields.hpp"

namespace raslam::io {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr const char* kDeadReckoningFile = "original_mat/aa3_dr.txt.gz";
constexpr const char* kInputsFile = "derived/rfsslam_inputs.dat.gz";
constexpr const char* kMeasurementsFile = "derived/rfsslam_measurements.dat.gz";
constexpr std::size_t kMaxLineBytes = 1 << 16;  // the longest real line has 120 bytes
// rfsslam_inputs.dat rounds aa3_dr to 3 decimals (seconds, m/s) and 4 (rad); the slack covers
// the binary representation of the printed numbers.
constexpr double kInputsTimeToleranceMillis = 0.5 + 1e-6;
constexpr double kInputsSpeedTolerance = 0.5e-3 + 1e-9;
constexpr double kInputsSteeringTolerance = 0.5e-4 + 1e-9;
// A time in seconds is on the millisecond grid when it is this close to it.
constexpr double kMillisTolerance = 1e-3;

// Whitespace-separated records of a fixed field count; '#' lines and blank lines are skipped.
class Records {
 public:
  Records(std::string path, std::size_t fields, const char* format)
      : lines_(std::move(path), kMaxLineBytes), fields_(fields), format_(format) {}

  /// The next record into operator[]; false at the end of the file.
  bool Next() {
    while (lines_.ReadLine()) {
      internal::SplitFields(lines_.line(), &tokens_);
      if (tokens_.empty() || tokens_[0][0] == '#') continue;
      if (tokens_.size() != fields_) {
        Fail("expected " + std::to_string(fields_) + " fields (" + format_ + "), found " +
             std::to_string(tokens_.size()));
      }
      ++records_;
      return true;
    }
    return false;
  }

  std::string_view operator[](std::size_t i) const { return tokens_[i]; }

  /// Field i as a finite number; `what` names it in the error.
  double Number(std::size_t i, const char* what) const {
    const std::string_view token = tokens_[i];
    double value = 0.0;
    const auto [last, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error == std::errc::result_out_of_range) {
      Fail(std::string(what) + " is out of range: '" + std::string(token) + "'");
    }
    if (error != std::errc() || last != token.data() + token.size()) {
      Fail(std::string(what) + " is not a number: '" + std::string(token) + "'");
    }
    if (!std::isfinite(value)) {
      Fail(std::string(what) + " is not finite: '" + std::string(token) + "'");
    }
    return value;
  }

  /// Field i as a whole number of milliseconds.
  long long Millis(std::size_t i, const char* what) const {
    const double value = Number(i, what);
    if (std::abs(value) > 1e15 || value != std::floor(value)) {
      Fail(std::string(what) + " is not a whole number of milliseconds: '" + std::string(tokens_[i]) + "'");
    }
    return static_cast<long long>(value);
  }

  /// Field i, a time in seconds, as milliseconds; it must lie on the millisecond grid.
  long long SecondsAsMillis(std::size_t i, const char* what) const {
    const double millis = Number(i, what) * 1000.0;
    if (std::abs(millis) > 1e15 || std::abs(millis - std::round(millis)) > kMillisTolerance) {
      Fail(std::string(what) + " is not a whole millisecond: '" + std::string(tokens_[i]) + "'");
    }
    return std::llround(millis);
  }

  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(lines_.path(), lines_.line_number(), message);
  }

  const std::string& path() const { return lines_.path(); }
  std::size_t line_number() const { return lines_.line_number(); }
  std::size_t records() const { return records_; }

 private:
  LineReader lines_;
  std::size_t fields_;
  const char* format_;
  std::vector<std::string_view> tokens_;
  std::size_t records_ = 0;
};

// "21.819" for 21819 ms.
std::string MillisText(long long millis) {
  const auto bits = static_cast<unsigned long long>(millis);
  const unsigned long long magnitude = millis < 0 ? 0ULL - bits : bits;
  char text[32];
  std::snprintf(text, sizeof text, "%s%llu.%03llu", millis < 0 ? "-" : "", magnitude / 1000, magnitude % 1000);
  return text;
}

std::string Join(const std::string& folder, const char* relative) {
  if (folder.empty() || folder.back() == '/') return folder + relative;
  return folder + "/" + relative;
}

// The motion of the rear-axle centre over `dt` seconds at encoder speed `speed` and steering
// `steering`, held constant: an arc of curvature tan(α) / L (header: Guivant & Nebot's model).
// Also returns the distance travelled along the arc (signed).
Pose2 AckermannStep(const VictoriaParkReaderOptions& car, double speed, double steering, double dt, double* distance) {
  const double tan_steering = std::tan(steering);
  const double center_speed = speed / (1.0 - tan_steering * car.encoder_left_of_center_meters / car.wheelbase_meters);
  const double d = center_speed * dt;
  const double turn = d * tan_steering / car.wheelbase_meters;
  *distance = d;
  // Chord of the arc: (d sin(θ)/θ, d (1 − cos θ)/θ), with the series near θ = 0.
  double along = 0.0;
  double across = 0.0;
  if (std::abs(turn) < 1e-6) {
    along = d * (1.0 - turn * turn / 6.0);
    across = d * turn / 2.0;
  } else {
    along = d * std::sin(turn) / turn;
    across = d * (1.0 - std::cos(turn)) / turn;
  }
  return Pose2(along, across, turn);
}

struct DeadReckoningSample {
  long long time_ms = 0;
  double speed = 0.0;     // m/s, of the encoder wheel
  double steering = 0.0;  // rad, left positive
};

struct Detection {
  long long time_ms = 0;  // in the measurement file's base
  double range = 0.0;
  double bearing = 0.0;  // raw: 0 = right
  double diameter = 0.0;
};

}  // namespace

class VictoriaParkReader::Impl {
 public:
  Impl(const std::string& folder, const VictoriaParkReaderOptions& options, VictoriaParkStats& stats)
      : options_(options),
        stats_(stats),
        robot_from_laser_(options.wheelbase_meters + options.laser_ahead_of_front_axle_meters,
                          options.laser_left_of_center_meters, 0.0),
        dead_reckoning_(Join(folder, kDeadReckoningFile), 3, "time_ms speed steering"),
        inputs_(Join(folder, kInputsFile), 3, "time_s speed steering"),
        measurements_(Join(folder, kMeasurementsFile), 4, "time_s range_m bearing_rad diameter_m") {
    next_sample_ = ReadSample();
    if (!next_sample_) throw InputError(dead_reckoning_.path(), 0, "no dead-reckoning samples");
    pending_ = ReadDetection();
    if (!pending_) throw InputError(measurements_.path(), 0, "no tree detections");
  }

  bool Next(Frame& frame) {
    if (!pending_) {
      Finish();
      return false;
    }
    Frame fresh;
    const long long file_ms = pending_->time_ms;
    const long long aa3_ms = file_ms + offset_ms_;
    while (pending_ && pending_->time_ms == file_ms) {
      fresh.features.push_back(Feature(*pending_));
      pending_ = ReadDetection();
    }
    fresh.index = stats_.frames;
    fresh.timestamp = MillisText(aa3_ms);
    fresh.time_seconds = static_cast<double>(aa3_ms) / 1000.0;
    fresh.robot_from_laser = robot_from_laser_;
    const Pose2 odom_from_robot = AdvanceTo(aa3_ms);
    if (options_.use_odometry) fresh.odom_from_robot = odom_from_robot;
    stats_.detections += fresh.features.size();
    ++stats_.frames;
    frame = std::move(fresh);
    return true;
  }

  const Pose2& robot_from_laser() const { return robot_from_laser_; }

 private:
  // The next aa3_dr sample, checked against its rfsslam_inputs.dat line; nullopt at the end.
  std::optional<DeadReckoningSample> ReadSample() {
    if (!dead_reckoning_.Next()) {
      if (inputs_.Next()) {
        inputs_.Fail("more lines than " + dead_reckoning_.path() + " (" + std::to_string(dead_reckoning_.records()) +
                     ")");
      }
      return std::nullopt;
    }
    DeadReckoningSample sample;
    sample.time_ms = dead_reckoning_.Millis(0, "time_ms");
    sample.speed = dead_reckoning_.Number(1, "speed");
    sample.steering = dead_reckoning_.Number(2, "steering");
    if (!(std::abs(sample.steering) < kPi / 2.0) ||
        !(1.0 - std::tan(sample.steering) * options_.encoder_left_of_center_meters / options_.wheelbase_meters > 0.0)) {
      dead_reckoning_.Fail("steering " + std::string(dead_reckoning_[2]) + " rad is impossible for the car's geometry");
    }
    if (previous_sample_ms_ && sample.time_ms <= *previous_sample_ms_) {
      dead_reckoning_.Fail("time does not increase: " + std::string(dead_reckoning_[0]) + " ms after " +
                           std::to_string(*previous_sample_ms_) + " ms");
    }
    previous_sample_ms_ = sample.time_ms;
    ++stats_.odometry_samples;
    CheckInputsLine(sample);
    return sample;
  }

  // The time base (see the header): the first inputs line fixes the offset, every line must
  // then repeat its aa3_dr line.
  void CheckInputsLine(const DeadReckoningSample& sample) {
    if (!inputs_.Next()) {
      throw InputError(
          inputs_.path(), 0,
          "ends before " + dead_reckoning_.path() + " (line " + std::to_string(dead_reckoning_.line_number()) + ")");
    }
    const double time_ms = inputs_.Number(0, "time_s") * 1000.0;
    // The bound of Records::Millis: beyond it llround has no long long to give and the offset
    // below would overflow.
    if (!(std::abs(time_ms) <= 1e15)) {
      inputs_.Fail("time_s is out of range: '" + std::string(inputs_[0]) + "'");
    }
    if (inputs_.records() == 1) {
      offset_ms_ = sample.time_ms - std::llround(time_ms);
      stats_.time_offset_seconds = static_cast<double>(offset_ms_) / 1000.0;
    }
    const double speed = inputs_.Number(1, "speed");
    const double steering = inputs_.Number(2, "steering");
    const auto where = " (" + dead_reckoning_.path() + " line " + std::to_string(dead_reckoning_.line_number()) + ")";
    if (!(std::abs(time_ms + static_cast<double>(offset_ms_) - static_cast<double>(sample.time_ms)) <=
          kInputsTimeToleranceMillis)) {
      inputs_.Fail("time " + std::string(inputs_[0]) + " s + offset " + MillisText(offset_ms_) +
                   " s is not the aa3_dr time " + MillisText(sample.time_ms) + " s" + where);
    }
    if (!(std::abs(speed - sample.speed) <= kInputsSpeedTolerance) ||
        !(std::abs(steering - sample.steering) <= kInputsSteeringTolerance)) {
      inputs_.Fail("speed and steering " + std::string(inputs_[1]) + " " + std::string(inputs_[2]) +
                   " are not aa3_dr's" + where);
    }
  }

  std::optional<Detection> ReadDetection() {
    if (!measurements_.Next()) return std::nullopt;
    Detection detection;
    detection.time_ms = measurements_.SecondsAsMillis(0, "time_s");
    detection.range = measurements_.Number(1, "range_m");
    detection.bearing = measurements_.Number(2, "bearing_rad");
    detection.diameter = measurements_.Number(3, "diameter_m");
    if (!(detection.range > 0.0)) {
      measurements_.Fail("range " + std::string(measurements_[1]) + " m is not positive");
    }
    if (!(detection.bearing >= 0.0 && detection.bearing <= kPi)) {
      measurements_.Fail("bearing " + std::string(measurements_[2]) + " rad is outside [0, pi]");
    }
    if (!(detection.diameter >= 0.0)) {
      measurements_.Fail("diameter " + std::string(measurements_[3]) + " m is negative");
    }
    if (previous_detection_ms_ && detection.time_ms < *previous_detection_ms_) {
      measurements_.Fail("time goes backwards: " + std::string(measurements_[0]) + " s after " +
                         MillisText(*previous_detection_ms_) + " s");
    }
    previous_detection_ms_ = detection.time_ms;
    return detection;
  }

  FeatureObservation Feature(const Detection& detection) const {
    const double bearing = detection.bearing - kPi / 2.0;  // centred, left positive
    const double c = std::cos(bearing);
    const double s = std::sin(bearing);
    const double r = detection.range;
    FeatureObservation feature;
    feature.center_robot = robot_from_laser_ * Eigen::Vector2d(r * c, r * s);
    feature.range_meters = r;
    feature.bearing_radians = bearing;
    feature.radius_meters = detection.diameter / 2.0;
    Eigen::Matrix2d polar_jacobian;  // d(center_robot) / d(range, bearing)
    polar_jacobian << c, -r * s, s, r * c;
    const Eigen::Matrix2d jacobian = robot_from_laser_.rotation() * polar_jacobian;
    const Eigen::Vector2d variances(options_.range_stddev_meters * options_.range_stddev_meters,
                                    options_.bearing_stddev_radians * options_.bearing_stddev_radians);
    feature.covariance = jacobian * variances.asDiagonal() * jacobian.transpose();
    return feature;
  }

  // Integrates the dead reckoning up to `time_ms` (aa3 time) and returns odom_from_robot there.
  Pose2 AdvanceTo(long long time_ms) {
    double distance = 0.0;
    while (next_sample_ && next_sample_->time_ms <= time_ms) {
      if (sample_) {
        const double dt = static_cast<double>(next_sample_->time_ms - sample_->time_ms) / 1000.0;
        odom_from_sample_ =
            odom_from_sample_ * AckermannStep(options_, sample_->speed, sample_->steering, dt, &distance);
        path_at_sample_meters_ += std::abs(distance);
      }
      sample_ = next_sample_;
      next_sample_ = ReadSample();
    }
    if (!sample_) {
      ++stats_.frames_before_odometry;
      stats_.odometry_path_meters = 0.0;
      return Pose2();
    }
    if (!next_sample_ && time_ms > sample_->time_ms) ++stats_.frames_after_odometry;
    const double dt = static_cast<double>(time_ms - sample_->time_ms) / 1000.0;
    const Pose2 odom_from_robot =
        odom_from_sample_ * AckermannStep(options_, sample_->speed, sample_->steering, dt, &distance);
    stats_.odometry_path_meters = path_at_sample_meters_ + std::abs(distance);
    return odom_from_robot;
  }

  // Reads and checks the rest of the dead reckoning (and so of the inputs file).
  void Finish() {
    while (next_sample_) next_sample_ = ReadSample();
  }

  const VictoriaParkReaderOptions& options_;
  VictoriaParkStats& stats_;
  const Pose2 robot_from_laser_;
  Records dead_reckoning_;
  Records inputs_;
  Records measurements_;
  long long offset_ms_ = 0;  // aa3 time − derived-file time
  std::optional<long long> previous_sample_ms_;
  std::optional<long long> previous_detection_ms_;
  // The dead reckoning: the latest sample at or before the latest frame, the robot there, the
  // sample after it (nullopt at the end of the file).
  std::optional<DeadReckoningSample> sample_;
  Pose2 odom_from_sample_;
  double path_at_sample_meters_ = 0.0;
  std::optional<DeadReckoningSample> next_sample_;
  std::optional<Detection> pending_;  // the first detection of the next frame
};

VictoriaParkReader::VictoriaParkReader(std::string folder, VictoriaParkReaderOptions options)
    : folder_(std::move(folder)), options_(std::move(options)) {
  const auto require = [](bool ok, const char* field, const char* condition) {
    if (!ok) {
      throw std::invalid_argument(std::string("VictoriaParkReaderOptions.") + field + " must be " + condition);
    }
  };
  require(options_.range_stddev_meters > 0.0 && std::isfinite(options_.range_stddev_meters), "range_stddev_meters",
          "> 0 and finite");
  require(options_.bearing_stddev_radians > 0.0 && std::isfinite(options_.bearing_stddev_radians),
          "bearing_stddev_radians", "> 0 and finite");
  require(options_.wheelbase_meters > 0.0 && std::isfinite(options_.wheelbase_meters), "wheelbase_meters",
          "> 0 and finite");
  require(std::isfinite(options_.encoder_left_of_center_meters), "encoder_left_of_center_meters", "finite");
  require(std::isfinite(options_.laser_ahead_of_front_axle_meters), "laser_ahead_of_front_axle_meters", "finite");
  require(std::isfinite(options_.laser_left_of_center_meters), "laser_left_of_center_meters", "finite");
  impl_ = std::make_unique<Impl>(folder_, options_, stats_);
}

VictoriaParkReader::~VictoriaParkReader() = default;

bool VictoriaParkReader::Next(Frame& frame) { return impl_->Next(frame); }

Pose2 VictoriaParkReader::robot_from_laser() const { return impl_->robot_from_laser(); }

std::vector<VictoriaParkGpsFix> ReadVictoriaParkGps(const std::string& path) {
  Records records(path, 3, "timeGps_ms Lo_m La_m");
  std::vector<VictoriaParkGpsFix> fixes;
  std::optional<long long> previous_ms;
  while (records.Next()) {
    const long long time_ms = records.Millis(0, "timeGps_ms");
    const double x = records.Number(1, "Lo_m");
    const double y = records.Number(2, "La_m");
    if (previous_ms && time_ms <= *previous_ms) {
      records.Fail("time does not increase: " + std::string(records[0]) + " ms after " + std::to_string(*previous_ms) +
                   " ms");
    }
    previous_ms = time_ms;
    VictoriaParkGpsFix fix;
    fix.timestamp = MillisText(time_ms);
    fix.time_seconds = static_cast<double>(time_ms) / 1000.0;
    fix.position_meters = Eigen::Vector2d(x, y);
    fixes.push_back(std::move(fix));
  }
  if (fixes.empty()) throw InputError(path, 0, "no GPS fixes");
  return fixes;
}

}  // namespace raslam::io
