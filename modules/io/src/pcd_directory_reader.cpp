#include "raslam/io/pcd_directory_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/core/trajectory.hpp"
#include "raslam/io/line_reader.hpp"
#include "raslam/io/trajectory_io.hpp"
#include "text_fields.hpp"

namespace raslam::io {
namespace {

namespace fs = std::filesystem;

constexpr double kTwoPi = 6.28318530717958647692;
constexpr std::size_t kMaxLineBytes = 1 << 20;
constexpr const char* kTimesFile = "times.txt";
constexpr const char* kOdometryFile = "odometry.tum";
constexpr std::string_view kPcdExtension = ".pcd";

void Validate(const PcdDirectoryReaderOptions& o) {
  if (!(o.no_return_range_meters > 0.0 && std::isfinite(o.no_return_range_meters))) {
    throw std::invalid_argument("PcdDirectoryReaderOptions.no_return_range_meters must be finite and > 0");
  }
  if (!(o.same_bearing_radians > 0.0 && o.same_bearing_radians < 0.1)) {
    throw std::invalid_argument("PcdDirectoryReaderOptions.same_bearing_radians must be in (0, 0.1)");
  }
  if (o.max_beams == 0) throw std::invalid_argument("PcdDirectoryReaderOptions.max_beams must be > 0");
}

// A time in seconds: the whole text a finite number (locale-independent).
std::optional<double> ParseSeconds(std::string_view text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [last, error] = std::from_chars(text.data(), end, value, std::chars_format::general);
  if (text.empty() || error != std::errc() || last != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

// The 1-based line of the `record`-th (0-based) pose of a TUM file, skipping '#' and blank lines
// as ReadTum does; 0 when the file is shorter.
std::size_t LineOfRecord(const std::string& path, std::size_t record) {
  LineReader reader(path, kMaxLineBytes);
  std::vector<std::string_view> fields;
  std::size_t seen = 0;
  while (reader.ReadLine()) {
    internal::SplitFields(reader.line(), &fields);
    if (fields.empty() || fields[0][0] == '#') continue;
    if (seen++ == record) return reader.line_number();
  }
  return 0;
}

struct ScanFile {
  std::string path;
  std::string timestamp;
  double time_seconds = 0.0;
};

struct Polar {
  double bearing;  ///< radians, in (-pi, pi]
  double range;    ///< metres, > 0
};

// The finite points at a positive range, in polar form, sorted by bearing.
std::vector<Polar> SortedPolar(const Points2f& points_laser) {
  std::vector<Polar> polar;
  polar.reserve(points_laser.size());
  for (const auto& p : points_laser) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
    const double range = std::hypot(static_cast<double>(p.x()), static_cast<double>(p.y()));
    if (!(range > 0.0)) continue;
    polar.push_back({std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x())), range});
  }
  std::sort(polar.begin(), polar.end(), [](const Polar& a, const Polar& b) { return a.bearing < b.bearing; });
  return polar;
}

// Distinct bearings: a bearing within `same_bearing_radians` of the last distinct one joins it.
std::vector<double> DistinctBearings(const std::vector<Polar>& polar, double same_bearing_radians) {
  std::vector<double> distinct;
  for (const Polar& p : polar) {
    if (distinct.empty() || p.bearing - distinct.back() >= same_bearing_radians) distinct.push_back(p.bearing);
  }
  return distinct;
}

// A one-beam scan at `bearing` with the nearest range; returns the points behind it.
std::size_t FillSingleBeam(const std::vector<Polar>& polar, double bearing, const PcdDirectoryReaderOptions& options,
                           LaserScan* scan) {
  double nearest = polar.front().range;
  for (const Polar& p : polar) nearest = std::min(nearest, p.range);
  scan->angle_min_radians = bearing;
  scan->ranges_meters.push_back(static_cast<float>(std::min(nearest, options.no_return_range_meters)));
  return polar.size() - 1;
}

double Unwrap(double bearing, double start) { return bearing < start ? bearing + kTwoPi : bearing; }

// The n >= 2 distinct bearings in scan order, unwrapped to increase from the first one. The scan
// starts after the widest gap round the circle (for a scan of less than a full turn, the gap
// behind the laser: the scan starts at the smallest bearing).
std::vector<double> UnwrapFromWidestGap(const std::vector<double>& distinct) {
  const std::size_t n = distinct.size();
  std::size_t widest = n - 1;  // gap n - 1: from the last bearing round to the first
  double widest_gap = distinct.front() + kTwoPi - distinct.back();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (distinct[i + 1] - distinct[i] > widest_gap) {
      widest_gap = distinct[i + 1] - distinct[i];
      widest = i;
    }
  }
  const double start = distinct[(widest + 1) % n];
  std::vector<double> unwrapped(n);
  for (std::size_t j = 0; j < n; ++j) unwrapped[j] = Unwrap(distinct[(widest + 1 + j) % n], start);
  return unwrapped;
}

// Beam spacing: the lower median of the gaps between consecutive unwrapped bearings.
double LowerMedianGap(const std::vector<double>& unwrapped) {
  std::vector<double> gaps(unwrapped.size() - 1);
  for (std::size_t j = 0; j + 1 < unwrapped.size(); ++j) gaps[j] = unwrapped[j + 1] - unwrapped[j];
  const auto median = gaps.begin() + static_cast<std::ptrdiff_t>((gaps.size() - 1) / 2);
  std::nth_element(gaps.begin(), median, gaps.end());
  return *median;
}

// Sets the scan's first angle a and spacing c: least squares of bearing = a + beam × c over the
// unwrapped bearings, with beam = round((bearing - start) / increment); `start` and `increment`
// themselves when the fitted spacing is not positive and finite.
void FitBeamAngles(const std::vector<double>& unwrapped, double start, double increment, LaserScan* scan) {
  const std::size_t n = unwrapped.size();
  double mean_beam = 0.0, mean_bearing = 0.0;
  for (const double u : unwrapped) {
    mean_beam += std::round((u - start) / increment);
    mean_bearing += u;
  }
  mean_beam /= static_cast<double>(n);
  mean_bearing /= static_cast<double>(n);
  double covariance = 0.0, variance = 0.0;
  for (const double u : unwrapped) {
    const double db = std::round((u - start) / increment) - mean_beam;
    covariance += db * (u - mean_bearing);
    variance += db * db;
  }
  const double slope = variance > 0.0 ? covariance / variance : 0.0;
  const bool refined = slope > 0.0 && std::isfinite(slope);
  scan->angle_increment_radians = refined ? slope : increment;
  scan->angle_min_radians = refined ? mean_bearing - slope * mean_beam : start;
}

// Fills `beams` ranges with the nearest point of each beam (beam round((bearing - start) /
// increment), the last one taking any beyond it), no_return_range_meters where none falls;
// returns the points behind a nearer one.
std::size_t BinRanges(const std::vector<Polar>& polar, double start, double increment, std::size_t beams,
                      const PcdDirectoryReaderOptions& options, LaserScan* scan) {
  const auto beam_of = [&](double bearing) {
    return static_cast<std::size_t>(std::llround((Unwrap(bearing, start) - start) / increment));
  };
  scan->ranges_meters.assign(beams, static_cast<float>(options.no_return_range_meters));
  std::vector<std::size_t> hits(beams, 0);
  for (const Polar& p : polar) {
    const std::size_t beam = std::min(beam_of(p.bearing), beams - 1);
    ++hits[beam];
    scan->ranges_meters[beam] = std::min(scan->ranges_meters[beam], static_cast<float>(p.range));
  }
  std::size_t behind = 0;
  for (const std::size_t h : hits) behind += h > 1 ? h - 1 : 0;
  return behind;
}

}  // namespace

LaserScan PointsToLaserScan(const Points2f& points_laser, const PcdDirectoryReaderOptions& options,
                            std::size_t* points_behind_nearer) {
  Validate(options);
  const std::vector<Polar> polar = SortedPolar(points_laser);
  if (points_behind_nearer != nullptr) *points_behind_nearer = 0;
  LaserScan scan;
  scan.no_return_range_meters = options.no_return_range_meters;
  if (polar.empty()) return scan;

  const std::vector<double> distinct = DistinctBearings(polar, options.same_bearing_radians);
  if (distinct.size() == 1) {
    const std::size_t behind = FillSingleBeam(polar, distinct.front(), options, &scan);
    if (points_behind_nearer != nullptr) *points_behind_nearer = behind;
    return scan;
  }
  const std::vector<double> unwrapped = UnwrapFromWidestGap(distinct);
  const double start = unwrapped.front();
  const double increment = LowerMedianGap(unwrapped);
  const double last_beam = std::round((unwrapped.back() - start) / increment);
  if (!(last_beam + 1.0 <= static_cast<double>(options.max_beams))) {
    throw std::length_error("the points' bearings give a beam spacing of " + std::to_string(increment) + " rad over " +
                            std::to_string(unwrapped.back() - start) + " rad: more than " +
                            std::to_string(options.max_beams) + " beams (max_beams)");
  }
  FitBeamAngles(unwrapped, start, increment, &scan);
  const std::size_t beams = static_cast<std::size_t>(last_beam) + 1;
  const std::size_t behind = BinRanges(polar, start, increment, beams, options, &scan);
  if (points_behind_nearer != nullptr) *points_behind_nearer = behind;
  return scan;
}

class PcdDirectoryReader::Impl {
 public:
  Impl(const std::string& directory, const PcdDirectoryReaderOptions& options, PcdDirectoryStats& stats)
      : directory_(directory), options_(options), stats_(stats) {
    std::error_code error;
    const fs::file_status status = fs::status(directory_, error);
    if (!fs::exists(status)) throw InputError(directory_, 0, "no such directory");
    if (!fs::is_directory(status)) throw InputError(directory_, 0, "not a directory");
    const fs::path times = fs::path(directory_) / kTimesFile;
    stats_.times_from_file = fs::exists(times, error);
    if (stats_.times_from_file) {
      ReadTimes(times.string());
    } else {
      ListTimedNames();
    }
    stats_.scans = files_.size();
    const fs::path odometry = fs::path(directory_) / kOdometryFile;
    if (options_.use_odometry && fs::exists(odometry, error)) ReadOdometry(odometry.string());
  }

  bool Next(Frame& frame) {
    if (next_ >= files_.size()) return false;
    const ScanFile& file = files_[next_];
    const Points2f points = ReadPcdScan(file.path);
    Frame fresh;
    fresh.index = stats_.frames;
    fresh.timestamp = file.timestamp;
    fresh.time_seconds = file.time_seconds;
    std::size_t behind = 0;
    try {
      fresh.scan = PointsToLaserScan(points, options_, &behind);
    } catch (const std::length_error& error) {
      throw InputError(file.path, 0, error.what());
    }
    if (fresh.scan.ranges_meters.empty() && layout_) {
      fresh.scan = *layout_;  // nothing seen: every beam of the laser a no-return
    } else if (!fresh.scan.ranges_meters.empty()) {
      layout_ = fresh.scan;
      std::fill(layout_->ranges_meters.begin(), layout_->ranges_meters.end(),
                static_cast<float>(options_.no_return_range_meters));
    }
    fresh.robot_from_laser = Pose2();
    if (!odometry_.empty()) {
      fresh.odom_from_robot = OdometryAt(file.time_seconds);
      if (!fresh.odom_from_robot) ++stats_.frames_outside_odometry;
    }
    for (const auto& p : points) stats_.points += (p.x() != 0.0f || p.y() != 0.0f) ? 1 : 0;
    stats_.points_behind_nearer += behind;
    frame = std::move(fresh);
    ++stats_.frames;
    ++next_;
    return true;
  }

 private:
  void ReadTimes(const std::string& path) {
    LineReader reader(path, kMaxLineBytes);
    std::vector<std::string_view> fields;
    std::map<std::string, std::size_t> line_of_name;
    while (reader.ReadLine()) {
      internal::SplitFields(reader.line(), &fields);
      if (fields.empty() || fields[0][0] == '#') continue;
      const std::size_t line = reader.line_number();
      if (fields.size() != 2) {
        throw InputError(path, line, "expected 2 fields (file seconds), found " + std::to_string(fields.size()));
      }
      const std::string name(fields[0]);
      const std::optional<double> seconds = ParseSeconds(fields[1]);
      if (!seconds) {
        throw InputError(path, line, "time is not a finite number: '" + std::string(fields[1]) + "'");
      }
      const auto [previous, inserted] = line_of_name.emplace(name, line);
      if (!inserted) {
        throw InputError(path, line,
                         "'" + name + "' is listed twice (first on line " + std::to_string(previous->second) + ")");
      }
      const fs::path file = fs::path(directory_) / name;
      std::error_code error;
      if (!fs::is_regular_file(file, error)) {
        throw InputError(path, line, "no file '" + name + "' in " + directory_);
      }
      files_.push_back({file.string(), std::string(fields[1]), *seconds});
    }
    if (files_.empty()) throw InputError(path, 0, "lists no scans");
  }

  void ListTimedNames() {
    std::error_code error;
    fs::directory_iterator entries(directory_, error);
    if (error) throw InputError(directory_, 0, "cannot read the directory: " + error.message());
    for (; entries != fs::directory_iterator(); entries.increment(error)) {
      const fs::path& path = entries->path();
      const std::string name = path.filename().string();
      if (name.size() <= kPcdExtension.size() ||
          name.compare(name.size() - kPcdExtension.size(), kPcdExtension.size(), kPcdExtension) != 0)
        continue;
      std::error_code type_error;
      if (!fs::is_regular_file(path, type_error)) continue;
      const std::string stem = name.substr(0, name.size() - kPcdExtension.size());
      const std::optional<double> seconds = ParseSeconds(stem);
      if (!seconds) {
        throw InputError(path.string(), 0,
                         "the file name is not a time in seconds (such as 1234.567890.pcd) and " + directory_ +
                             " has no " + kTimesFile);
      }
      files_.push_back({path.string(), stem, *seconds});
    }
    if (error) throw InputError(directory_, 0, "cannot read the directory: " + error.message());
    if (files_.empty()) {
      throw InputError(directory_, 0, std::string("no *.pcd files and no ") + kTimesFile);
    }
    std::sort(files_.begin(), files_.end(), [](const ScanFile& a, const ScanFile& b) {
      return a.time_seconds != b.time_seconds ? a.time_seconds < b.time_seconds : a.path < b.path;
    });
  }

  void ReadOdometry(const std::string& path) {
    odometry_ = ReadTum(path);
    for (std::size_t i = 1; i < odometry_.size(); ++i) {
      if (odometry_[i].time_seconds < odometry_[i - 1].time_seconds) {
        throw InputError(
            path, LineOfRecord(path, i),
            "time " + odometry_[i].timestamp + " is before the previous pose's " + odometry_[i - 1].timestamp);
      }
    }
    stats_.odometry_samples = odometry_.size();
  }

  // Odometry at `t`: linear in x, y and the heading's shortest turn between the samples around
  // it; nullopt outside the samples' span.
  std::optional<Pose2> OdometryAt(double t) const {
    if (t < odometry_.front().time_seconds || t > odometry_.back().time_seconds) return std::nullopt;
    const auto after =
        std::lower_bound(odometry_.begin(), odometry_.end(), t,
                         [](const StampedPose& sample, double time) { return sample.time_seconds < time; });
    if (after->time_seconds == t) return after->pose;
    const StampedPose& before = *(after - 1);  // after != begin: t > the first sample's time
    const double s = (t - before.time_seconds) / (after->time_seconds - before.time_seconds);
    const Pose2& a = before.pose;
    const Pose2& b = after->pose;
    return Pose2(a.x() + s * (b.x() - a.x()), a.y() + s * (b.y() - a.y()),
                 a.theta() + s * NormalizeAngle(b.theta() - a.theta()));
  }

  const std::string& directory_;
  const PcdDirectoryReaderOptions& options_;
  PcdDirectoryStats& stats_;
  std::vector<ScanFile> files_;
  Trajectory odometry_;
  std::optional<LaserScan> layout_;  // the last scan's beams, all no-returns
  std::size_t next_ = 0;
};

PcdDirectoryReader::PcdDirectoryReader(std::string directory, PcdDirectoryReaderOptions options)
    : directory_(std::move(directory)), options_(std::move(options)) {
  Validate(options_);
  impl_ = std::make_unique<Impl>(directory_, options_, stats_);
}

PcdDirectoryReader::~PcdDirectoryReader() = default;

bool PcdDirectoryReader::Next(Frame& frame) { return impl_->Next(frame); }

}  // namespace raslam::io
