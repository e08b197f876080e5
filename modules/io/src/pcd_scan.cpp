#include "raslam/io/pcd_scan.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <pcl/PCLPointCloud2.h>
#include <pcl/PCLPointField.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::io {
namespace {

constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
constexpr std::uint64_t kMaxFieldCount = 1 << 20;  // COUNT of one field
// LZF (DATA binary_compressed) turns 3 bytes into at most 264: the most a compressed body holds.
constexpr std::uint64_t kMaxLzfExpansion = 88;
// The header lines in the order the PCD format gives them. VERSION, COUNT, VIEWPOINT and POINTS
// may be left out, COLUMNS is the old name of FIELDS.
constexpr std::string_view kHeaderKeys[] = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                            "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};

constexpr const char* kSpace = " \t\n\v\f\r";  // what PCL's istream >> skips

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t at = 0;
  while ((at = line.find_first_not_of(kSpace, at)) != std::string_view::npos) {
    const std::size_t end = std::min(line.find_first_of(kSpace, at), line.size());
    tokens.push_back(line.substr(at, end - at));
    at = end;
  }
  return tokens;
}

// PCL reads on after the DATA line: it skips empty lines, '#' lines and VERSION lines and takes a
// line whose first word starts with another header key for one more header line, up to the first
// line that is neither (binary data spelling COLUMNS crashed it). Returns that first word when
// `data`, what follows a DATA line, starts so; an empty view when PCL reads it as data.
std::string_view HeaderLikeStart(std::string_view data) {
  for (std::size_t begin = 0; begin < data.size();) {
    const std::size_t newline = data.find('\n', begin);
    const std::size_t end = newline == std::string_view::npos ? data.size() : newline + 1;
    const std::string_view line = data.substr(begin, end - begin);
    begin = end;
    if (line == "\n") continue;
    const std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty()) return {};
    const std::string_view word = tokens[0];
    if (word[0] == '#' || word.substr(0, 7) == "VERSION") continue;
    if (word.substr(0, 7) == "COLUMNS") return word;
    for (const std::string_view key : kHeaderKeys) {
      if (word.substr(0, key.size()) == key) return word;
    }
    return {};
  }
  return {};
}

// The header of a PCD file, checked before PCL reads the file, which trusts it: PCL 1.13 crashes
// (SIGSEGV) on a file without a FIELDS line, such as any text or binary file that is not a PCD,
// sizes its buffers from repeated or contradicting lines, and allocates for the points the header
// promises before it reads them. Each line may appear once, in the format's order; FIELDS must
// name x, y and z; SIZE (1, 2, 4 or 8), TYPE (I, U or F) and COUNT give one value per field; and
// the data after the header must be able to hold the points and must not start like a header
// line.
class PcdHeader {
 public:
  explicit PcdHeader(const std::string& path) : path_(path) {}

  // Reads and checks the header; returns the number of points.
  std::uint64_t Check() {
    errno = 0;
    std::ifstream in(path_, std::ios::binary | std::ios::ate);
    if (!in.is_open()) {
      throw InputError(path_, 0, std::string("cannot open: ") + (errno != 0 ? std::strerror(errno) : "?"));
    }
    const std::uint64_t file_bytes = static_cast<std::uint64_t>(in.tellg());
    in.seekg(0);
    std::string head(kMaxHeaderBytes, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    std::size_t begin = 0;
    for (std::size_t line = 1; begin < head.size(); ++line) {
      const std::size_t newline = head.find('\n', begin);
      const std::size_t end = newline == std::string::npos ? head.size() : newline + 1;
      const std::string_view text = std::string_view(head).substr(begin, end - begin);
      begin = end;
      if (text == "\n") continue;  // PCL skips empty lines
      const std::vector<std::string_view> tokens = Tokens(text);
      if (tokens.empty()) Fail(line, "a header line of white space (PCL ends the header there)");
      if (tokens[0][0] == '#') continue;
      if (!HeaderLine(line, tokens)) continue;
      const std::uint64_t points = Points(line, file_bytes - begin);
      CheckDataStart(in, begin, line);
      if (points > 0 && data_ == "binary_compressed") CheckCompressedSizes(in, begin, line, points);
      return points;
    }
    throw InputError(path_, 0, "not a PCD file: no DATA line");
  }

 private:
  // One header line; true for the DATA line, the last.
  bool HeaderLine(std::size_t line, const std::vector<std::string_view>& tokens) {
    const std::string_view key = tokens[0] == "COLUMNS" ? "FIELDS" : tokens[0];
    const std::size_t index = static_cast<std::size_t>(std::find(std::begin(kHeaderKeys), std::end(kHeaderKeys), key) -
                                                       std::begin(kHeaderKeys));
    if (index == std::size(kHeaderKeys)) {
      throw InputError(path_, 0, "not a PCD file: header line " + std::to_string(line) + " is no PCD header field");
    }
    if (index < next_key_) {
      throw InputError(path_, line, std::string(tokens[0]) + " repeated or out of the PCD header's order");
    }
    next_key_ = index + 1;
    const std::vector<std::string_view> values(tokens.begin() + 1, tokens.end());
    if (key == "FIELDS") {
      field_count_ = values.size();
      for (const char* name : {"x", "y", "z"}) {
        if (std::find(values.begin(), values.end(), name) == values.end())
          throw InputError(path_, 0, "PCD file has no x, y, z fields");
      }
    } else if (key == "SIZE" || key == "COUNT") {
      PerField(line, key, values.size());
      for (const std::string_view value : values) {
        const std::uint64_t n = Unsigned(line, key, value);
        if (key == "SIZE" ? n != 1 && n != 2 && n != 4 && n != 8 : n < 1 || n > kMaxFieldCount)
          Fail(line, std::string(key) + " value '" + std::string(value) + "' is out of range");
        (key == "SIZE" ? sizes_ : counts_).push_back(n);
      }
    } else if (key == "TYPE") {
      PerField(line, key, values.size());
      for (const std::string_view value : values) {
        if (value != "I" && value != "U" && value != "F")
          Fail(line, "TYPE '" + std::string(value) + "' is not I, U or F");
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      if (values.size() != 1) Fail(line, std::string(key) + " needs one number");
      const std::uint64_t n = Unsigned(line, key, values[0]);
      if (n > std::numeric_limits<std::uint32_t>::max()) Fail(line, std::string(key) + " is out of range");
      (key == "WIDTH" ? width_ : key == "HEIGHT" ? height_ : points_) = n;
    } else if (key == "DATA") {
      if (values.size() != 1 || (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed"))
        Fail(line, "DATA must be ascii, binary or binary_compressed");
      data_.assign(values[0]);
      return true;
    }
    return false;
  }

  // The number of points, which `data_bytes` after the DATA line (at `line`) must be able to hold.
  std::uint64_t Points(std::size_t line, std::uint64_t data_bytes) {
    if (field_count_ == 0) throw InputError(path_, 0, "PCD file has no x, y, z fields");
    if (sizes_.empty() || !typed_) Fail(line, "the header has no SIZE or no TYPE line");
    const std::uint64_t points = std::max(points_.value_or(0), width_.value_or(0) * height_.value_or(1));
    std::uint64_t values = 0;
    for (std::size_t i = 0; i < field_count_; ++i) {
      const std::uint64_t count = counts_.empty() ? 1 : counts_[i];
      values += count;
      point_bytes_ += count * sizes_[i];
    }
    // Each ASCII value takes a digit and a separator at least.
    const std::uint64_t most = data_ == "ascii"    ? data_bytes / values
                               : data_ == "binary" ? data_bytes / point_bytes_
                                                   : kMaxLzfExpansion * data_bytes / point_bytes_;
    if (points > most) {
      Fail(line, "the header promises " + std::to_string(points) + " points, more than the " +
                     std::to_string(data_bytes) + " bytes of data after it hold");
    }
    return points;
  }

  // The data from `data_start` on must not start like a header line (HeaderLikeStart).
  void CheckDataStart(std::ifstream& in, std::size_t data_start, std::size_t line) const {
    std::string data(kMaxHeaderBytes, '\0');
    in.clear();
    in.seekg(static_cast<std::streamoff>(data_start));
    in.read(data.data(), static_cast<std::streamsize>(data.size()));
    data.resize(static_cast<std::size_t>(in.gcount()));
    const std::string_view word = HeaderLikeStart(data);
    if (!word.empty()) {
      Fail(line, "the data after the DATA line starts with a header line ('" + std::string(word) +
                     "'), which PCL would read as one");
    }
  }

  // A compressed body starts with its compressed and uncompressed sizes, which PCL allocates for:
  // the compressed data must be in the file and inflate to the points.
  void CheckCompressedSizes(std::ifstream& in, std::size_t data_start, std::size_t line, std::uint64_t points) const {
    std::uint32_t sizes[2] = {0, 0};
    in.clear();
    in.seekg(static_cast<std::streamoff>(data_start));
    if (!in.read(reinterpret_cast<char*>(sizes), sizeof sizes)) Fail(line, "the compressed data has no sizes");
    const std::uint64_t data_bytes = static_cast<std::uint64_t>(in.seekg(0, std::ios::end).tellg()) - data_start;
    if (sizes[0] > data_bytes - sizeof sizes || sizes[1] != points * point_bytes_) {
      Fail(line, "the compressed data's sizes (" + std::to_string(sizes[0]) + " compressed, " +
                     std::to_string(sizes[1]) + " uncompressed) do not fit the file and its " + std::to_string(points) +
                     " points");
    }
  }

  void PerField(std::size_t line, std::string_view key, std::size_t values) {
    if (key == "TYPE") typed_ = true;
    if (values != field_count_) {
      Fail(line, std::string(key) + " gives " + std::to_string(values) + " values for " + std::to_string(field_count_) +
                     " FIELDS");
    }
  }

  std::uint64_t Unsigned(std::size_t line, std::string_view key, std::string_view text) const {
    std::uint64_t value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size()) {
      Fail(line, std::string(key) + " value '" + std::string(text) + "' is not a number");
    }
    return value;
  }

  [[noreturn]] void Fail(std::size_t line, const std::string& message) const { throw InputError(path_, line, message); }

  const std::string& path_;
  std::size_t next_key_ = 0;  // the header lines before kHeaderKeys[next_key_] have been read
  std::size_t field_count_ = 0;
  std::vector<std::uint64_t> sizes_;
  std::vector<std::uint64_t> counts_;
  bool typed_ = false;
  std::uint64_t point_bytes_ = 0;  // of one point, from SIZE and COUNT
  std::optional<std::uint64_t> width_, height_, points_;
  std::string data_;  // ascii, binary or binary_compressed
};

// Field `name` of the cloud: a float (TYPE F, SIZE 4 or 8) inside the point; its size in bytes.
std::size_t FloatField(const std::string& path, const pcl::PCLPointCloud2& cloud, const char* name,
                       const pcl::PCLPointField** field) {
  const auto found = std::find_if(cloud.fields.begin(), cloud.fields.end(),
                                  [name](const pcl::PCLPointField& f) { return f.name == name; });
  if (found == cloud.fields.end()) throw InputError(path, 0, std::string("PCD file has no ") + name + " field");
  const std::size_t size = found->datatype == pcl::PCLPointField::FLOAT32   ? 4
                           : found->datatype == pcl::PCLPointField::FLOAT64 ? 8
                                                                            : 0;
  if (size == 0) throw InputError(path, 0, std::string("the ") + name + " field is not a float (TYPE F, SIZE 4 or 8)");
  if (std::size_t{found->offset} + size > cloud.point_step)
    throw InputError(path, 0, std::string("the ") + name + " field does not fit in a point (SIZE disagrees with TYPE)");
  *field = &*found;
  return size;
}

double FieldValue(const std::uint8_t* point, const pcl::PCLPointField& field, std::size_t size) {
  if (size == 4) {
    float value = 0.0f;
    std::memcpy(&value, point + field.offset, sizeof value);
    return value;
  }
  double value = 0.0;
  std::memcpy(&value, point + field.offset, sizeof value);
  return value;
}

// The x and y of each point PCL read, checked against the data's layout. Not by
// pcl::fromPCLPointCloud2, which trusts the header: it copies four bytes per field whatever SIZE
// says, reading past the data, and takes the address of the first point of an empty cloud.
Points2f PlanarPoints(const std::string& path, const pcl::PCLPointCloud2& cloud) {
  const pcl::PCLPointField* x = nullptr;
  const pcl::PCLPointField* y = nullptr;
  const std::size_t x_size = FloatField(path, cloud, "x", &x);
  const std::size_t y_size = FloatField(path, cloud, "y", &y);
  const std::size_t width = cloud.width, height = cloud.height;
  const std::size_t point_step = cloud.point_step, row_step = cloud.row_step;
  if (row_step < width * point_step || cloud.data.size() < height * row_step)
    throw InputError(path, 0, "the point data is shorter than WIDTH x HEIGHT points");
  Points2f points;
  points.reserve(width * height);
  for (std::size_t row = 0; row < height; ++row) {
    for (std::size_t col = 0; col < width; ++col) {
      const std::uint8_t* point = cloud.data.data() + row * row_step + col * point_step;
      const float px = static_cast<float>(FieldValue(point, *x, x_size));
      const float py = static_cast<float>(FieldValue(point, *y, y_size));
      if (std::isfinite(px) && std::isfinite(py)) points.emplace_back(px, py);
    }
  }
  return points;
}

}  // namespace

Points2f ReadPcdScan(const std::string& path) {
  if (PcdHeader(path).Check() == 0) return {};  // PCL would print "No points to read"
  pcl::PCLPointCloud2 blob;
  try {
    if (pcl::io::loadPCDFile(path, blob) < 0) throw InputError(path, 0, "not a readable PCD file");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& error) {
    throw InputError(path, 0, std::string("not a readable PCD file: ") + error.what());
  }
  return PlanarPoints(path, blob);
}

void WritePcdScan(const std::string& path, const Points2f& points) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(points.size());
  for (const auto& point : points) cloud.push_back(pcl::PointXYZ(point.x(), point.y(), 0.0f));
  cloud.width = static_cast<std::uint32_t>(points.size());
  cloud.height = 1;
  cloud.is_dense = true;

  if (cloud.empty()) {  // PCL warns on stdout about an empty cloud; the header alone is the file
    WriteFileAtomically(path, pcl::PCDWriter::generateHeader(cloud) + "DATA binary\n");
    return;
  }
  // The binary data, x y z per point. When it starts like a header line PCL would not read it
  // back, so such a cloud goes out as ASCII with the 9 digits that give each float back exactly.
  std::string data(cloud.size() * 3 * sizeof(float), '\0');
  for (std::size_t i = 0; i < cloud.size(); ++i)
    std::memcpy(&data[i * 3 * sizeof(float)], cloud[i].data, 3 * sizeof(float));
  const bool binary = HeaderLikeStart(data).empty();
  const std::string temporary_path = path + ".tmp." + std::to_string(::getpid());
  std::string failure;
  errno = 0;
  try {
    const int written = binary ? pcl::io::savePCDFileBinary(temporary_path, cloud)
                               : pcl::PCDWriter().writeASCII(temporary_path, cloud, 9);
    if (written < 0) failure = "PCL could not write it";
  } catch (const std::exception& error) {
    const int saved_errno = errno;
    failure = error.what();
    if (saved_errno != 0) failure += std::string(" (") + std::strerror(saved_errno) + ")";
  }
  if (failure.empty() && std::rename(temporary_path.c_str(), path.c_str()) != 0) {
    failure = std::string("cannot rename ") + temporary_path + ": " + std::strerror(errno);
  }
  if (!failure.empty()) {
    std::remove(temporary_path.c_str());
    throw OutputError(path, "cannot write: " + failure);
  }
}

}  // namespace raslam::io
