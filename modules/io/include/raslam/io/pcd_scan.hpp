#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

namespace raslam::io {

using Points2f = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

/// Reads a PCD file (any PCL point type with x, y, z; x and y floats of SIZE 4 or 8) as planar
/// points; z is dropped, and so are points whose x or y is not finite (the holes of an organised
/// cloud). Throws InputError when the file is unreadable or not a PCD, when x or y is not a float
/// or does not fit in a point (SIZE disagreeing with TYPE), or when the data is shorter than
/// WIDTH x HEIGHT points.
Points2f ReadPcdScan(const std::string& path);

/// Writes planar points as a binary pcl::PointXYZ PCD at z = 0, atomically; as ASCII, which reads
/// back to the same floats, in the rare case that the binary data would start like a header line
/// (PCL reads on after the DATA line). Throws OutputError.
void WritePcdScan(const std::string& path, const Points2f& points);

}  // namespace raslam::io
