#include "raslam/io/pcd_scan.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::io {
namespace {

constexpr std::size_t kMaxHeaderBytes = 64 * 1024;

// Checks the header before PCL reads the file: PCL 1.13 crashes (SIGSEGV) on a file without a
// FIELDS line, such as any text or binary file that is not a PCD. Returns the POINTS count, or -1
// when the header has none (PCL then takes WIDTH * HEIGHT).
long long CheckPcdHeader(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) {
    throw InputError(path, 0,
                     std::string("cannot open: ") + (errno != 0 ? std::strerror(errno) : "?"));
  }
  std::string head(kMaxHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::istringstream lines(head);
  std::string line;
  bool has_x = false, has_y = false, has_z = false;
  long long points = -1;
  std::size_t line_number = 0;
  while (std::getline(lines, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream tokens(line);
    std::string key;
    tokens >> key;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::string name; tokens >> name;) {
        has_x |= name == "x";
        has_y |= name == "y";
        has_z |= name == "z";
      }
    } else if (key == "POINTS") {
      if (!(tokens >> points) || points < 0) throw InputError(path, line_number, "bad POINTS");
    } else if (key == "DATA") {
      if (!has_x || !has_y || !has_z) throw InputError(path, 0, "PCD file has no x, y, z fields");
      return points;
    } else if (key != "VERSION" && key != "SIZE" && key != "TYPE" && key != "COUNT" &&
               key != "WIDTH" && key != "HEIGHT" && key != "VIEWPOINT") {
      throw InputError(path, 0, "not a PCD file: header line " + std::to_string(line_number) +
                                    " is no PCD header field");
    }
  }
  throw InputError(path, 0, "not a PCD file: no DATA line");
}

}  // namespace

Points2f ReadPcdScan(const std::string& path) {
  if (CheckPcdHeader(path) == 0) return {};  // PCL would print "No points to read"
  pcl::PCLPointCloud2 blob;
  try {
    if (pcl::io::loadPCDFile(path, blob) < 0) throw InputError(path, 0, "not a readable PCD file");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& error) {
    throw InputError(path, 0, std::string("not a readable PCD file: ") + error.what());
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  Points2f points;
  points.reserve(cloud.size());
  for (const auto& point : cloud) {
    if (std::isfinite(point.x) && std::isfinite(point.y)) points.emplace_back(point.x, point.y);
  }
  return points;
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
  const std::string temporary_path = path + ".tmp." + std::to_string(::getpid());
  std::string failure;
  errno = 0;
  try {
    if (pcl::io::savePCDFileBinary(temporary_path, cloud) < 0) failure = "PCL could not write it";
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
