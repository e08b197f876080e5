#pragma once

#include <string>

#include "raslam/ramf/feature_map.hpp"

namespace raslam::map_io {

/// landmarks.csv: `id,x,y,radius,sigma_x,sigma_y,times_seen` per confirmed landmark, metres,
/// written atomically. Throws OutputError.
void WriteLandmarksCsv(const ramf::FeatureMap& map, const std::string& path);

/// Reads landmarks.csv as WriteLandmarksCsv writes it (header line, then one landmark per line):
/// position, radius and times seen as written, covariance diag(sigma_x², sigma_y²), radius
/// variance 0; every landmark read is one ramf::FeatureMap::AddSaved takes. Throws InputError
/// with the file and line for a malformed line, a sigma whose square is 0 or infinite, an id
/// listed twice and the largest long as an id (no id would be left for a new landmark).
ramf::FeatureMap::Landmarks ReadLandmarksCsv(const std::string& path);

}  // namespace raslam::map_io
