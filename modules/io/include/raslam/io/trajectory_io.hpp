#pragma once

#include <string>
#include <vector>

#include "raslam/core/trajectory.hpp"

namespace raslam::io {

/// Reads a relations file: one relation per line, `t1 t2 x y z roll pitch yaw` (metres, radians;
/// z, roll and pitch must be 0 for a planar relation), '#' lines and blank lines skipped. The
/// timestamps keep their exact text. Throws InputError with file and line on a malformed line
/// and on a file that is unreadable or holds no relation.
std::vector<Relation> ReadRelations(const std::string& path);

/// Reads a TUM trajectory: `timestamp x y z qx qy qz qw` per line ('#' and blank lines skipped);
/// the heading is the yaw of the quaternion. Timestamps keep their exact text. Throws InputError
/// with file and line on a malformed line and on a file that is unreadable or holds no pose.
Trajectory ReadTum(const std::string& path);

/// Writes a TUM trajectory atomically (temporary file, then rename), one line per pose with the
/// pose's timestamp text as written, z = 0 and the heading as a quaternion about z.
/// Throws OutputError when the file cannot be written.
void WriteTum(const std::string& path, const Trajectory& trajectory);

/// Writes relations in the format ReadRelations reads (`t1 t2 x y 0 0 0 yaw`, 9 decimals),
/// atomically. Throws OutputError for a timestamp that is not one field or a non-finite relation,
/// and when the file cannot be written.
void WriteRelations(const std::string& path, const std::vector<Relation>& relations);

}  // namespace raslam::io
