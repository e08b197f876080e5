#include "raslam/io/trajectory_io.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"
#include "text_fields.hpp"

namespace raslam::io {
namespace {

// |z|, |roll|, |pitch| above this make a relation non-planar.
constexpr double kPlanarTolerance = 1e-9;

using internal::AppendFixed;
using internal::IsOneField;
using internal::IsSpace;

// Reads a whitespace-separated text file of fixed-width records, skipping '#' and blank lines.
class RecordReader {
 public:
  RecordReader(std::string path, std::size_t fields, const char* format)
      : path_(std::move(path)), fields_(fields), format_(format) {
    errno = 0;
    stream_.open(path_, std::ios::in | std::ios::binary);
    if (!stream_.is_open()) {
      throw InputError(path_, 0, std::string("cannot open: ") + (errno != 0 ? std::strerror(errno) : "?"));
    }
  }

  /// Reads the next record into tokens(); false at the end of the file.
  bool Next() {
    while (std::getline(stream_, line_)) {
      ++line_number_;
      internal::SplitFields(line_, &tokens_);
      if (tokens_.empty() || tokens_[0][0] == '#') continue;
      if (tokens_.size() != fields_) {
        Fail("expected " + std::to_string(fields_) + " fields (" + format_ + "), found " +
             std::to_string(tokens_.size()));
      }
      return true;
    }
    if (stream_.bad()) throw InputError(path_, 0, "cannot read: " + std::string(std::strerror(errno)));
    return false;
  }

  std::string_view operator[](std::size_t i) const { return tokens_[i]; }

  /// Field i as a finite number; `what` names it in the error.
  double Number(std::size_t i, const char* what) const {
    const std::string_view token = tokens_[i];
    double value = 0.0;
    const auto [last, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error != std::errc() || last != token.data() + token.size()) {
      Fail(std::string(what) + " is not a number: '" + std::string(token) + "'");
    }
    if (!std::isfinite(value)) {
      Fail(std::string(what) + " is not finite: '" + std::string(token) + "'");
    }
    return value;
  }

  [[noreturn]] void Fail(const std::string& message) const { throw InputError(path_, line_number_, message); }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::size_t fields_;
  const char* format_;
  std::ifstream stream_;
  std::string line_;
  std::size_t line_number_ = 0;
  std::vector<std::string_view> tokens_;
};

}  // namespace

std::vector<Relation> ReadRelations(const std::string& path) {
  RecordReader reader(path, 8, "t1 t2 x y z roll pitch yaw");
  std::vector<Relation> relations;
  while (reader.Next()) {
    reader.Number(0, "t1");
    reader.Number(1, "t2");
    const double x = reader.Number(2, "x");
    const double y = reader.Number(3, "y");
    const double z = reader.Number(4, "z");
    const double roll = reader.Number(5, "roll");
    const double pitch = reader.Number(6, "pitch");
    const double yaw = reader.Number(7, "yaw");
    if (std::abs(z) > kPlanarTolerance || std::abs(roll) > kPlanarTolerance || std::abs(pitch) > kPlanarTolerance) {
      reader.Fail("not a planar relation: z, roll and pitch must be 0");
    }
    relations.push_back({std::string(reader[0]), std::string(reader[1]), Pose2(x, y, yaw)});
  }
  if (relations.empty()) throw InputError(path, 0, "no relations");
  return relations;
}

Trajectory ReadTum(const std::string& path) {
  RecordReader reader(path, 8, "timestamp x y z qx qy qz qw");
  Trajectory trajectory;
  while (reader.Next()) {
    const double time_seconds = reader.Number(0, "timestamp");
    const double x = reader.Number(1, "x");
    const double y = reader.Number(2, "y");
    reader.Number(3, "z");
    const double qx = reader.Number(4, "qx");
    const double qy = reader.Number(5, "qy");
    const double qz = reader.Number(6, "qz");
    const double qw = reader.Number(7, "qw");
    const double norm_squared = qx * qx + qy * qy + qz * qz + qw * qw;
    if (!(norm_squared > 1e-12)) reader.Fail("zero quaternion");
    // Yaw of a quaternion of any norm (the Z-Y-X Euler angle about z).
    const double yaw = std::atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz);
    trajectory.push_back({std::string(reader[0]), time_seconds, Pose2(x, y, yaw)});
  }
  if (trajectory.empty()) throw InputError(path, 0, "no poses");
  return trajectory;
}

void WriteTum(const std::string& path, const Trajectory& trajectory) {
  std::string text;
  text.reserve(trajectory.size() * 80);
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& stamped = trajectory[i];
    const Pose2& pose = stamped.pose;
    if (!IsOneField(stamped.timestamp)) {
      throw OutputError(path, "pose " + std::to_string(i) + ": timestamp '" + stamped.timestamp +
                                  "' cannot be written as a TUM field");
    }
    if (!IsFinite(pose)) {
      throw OutputError(path, "pose " + std::to_string(i) + " (" + stamped.timestamp + ") is not finite");
    }
    text += stamped.timestamp;
    text += ' ';
    AppendFixed(pose.x(), 6, &text);
    text += ' ';
    AppendFixed(pose.y(), 6, &text);
    text += " 0.000000 0.000000 0.000000 ";
    AppendFixed(std::sin(pose.theta() / 2.0), 9, &text);
    text += ' ';
    AppendFixed(std::cos(pose.theta() / 2.0), 9, &text);
    text += '\n';
  }
  WriteFileAtomically(path, text);
}

void WriteRelations(const std::string& path, const std::vector<Relation>& relations) {
  std::string text;
  text.reserve(relations.size() * 100);
  for (std::size_t i = 0; i < relations.size(); ++i) {
    const Relation& relation = relations[i];
    const Pose2& pose = relation.first_from_second;
    if (!IsOneField(relation.timestamp1) || !IsOneField(relation.timestamp2)) {
      throw OutputError(path, "relation " + std::to_string(i) + ": timestamp '" +
                                  (IsOneField(relation.timestamp1) ? relation.timestamp2 : relation.timestamp1) +
                                  "' cannot be written as a field");
    }
    if (!IsFinite(pose)) {
      throw OutputError(path, "relation " + std::to_string(i) + " is not finite");
    }
    text += relation.timestamp1;
    text += ' ';
    text += relation.timestamp2;
    text += ' ';
    AppendFixed(pose.x(), 9, &text);
    text += ' ';
    AppendFixed(pose.y(), 9, &text);
    text += " 0.000000 0.000000 0.000000 ";
    AppendFixed(pose.theta(), 9, &text);
    text += '\n';
  }
  WriteFileAtomically(path, text);
}

}  // namespace raslam::io
