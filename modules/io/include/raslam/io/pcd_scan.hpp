#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

namespace raslam::io {

using Points2f = std::vector<Eigen::Vector2f, Eigen::aligned_allocator<Eigen::Vector2f>>;

/// Reads a PCD file (any PCL point type with x, y, z) as planar points; z is dropped, and so are
/// points whose x or y is not finite (the holes of an organised cloud).
/// Throws InputError when the file is unreadable or not a PCD.
Points2f ReadPcdScan(const std::string& path);

/// Writes planar points as a binary pcl::PointXYZ PCD at z = 0, atomically. Throws OutputError.
void WritePcdScan(const std::string& path, const Points2f& points);

}  // namespace raslam::io
