#include "raslam/map_io/landmarks_csv.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include "number_text.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/atomic_file.hpp"

namespace raslam::map_io {

using internal::ExactNumber;
using ramf::Landmark;

ramf::FeatureMap::Landmarks ReadLandmarksCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open the landmarks");
  ramf::FeatureMap::Landmarks landmarks;
  std::map<long, std::size_t> line_of_id;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1) {
      if (line.rfind("id,x,y,radius,sigma_x,sigma_y,times_seen", 0) != 0)
        throw InputError(path, 1,
                         "not a landmarks file (its header is not 'id,x,y,radius,sigma_x,sigma_y,times_seen')");
      continue;
    }
    if (line.empty()) continue;
    std::istringstream fields(line);
    Landmark l;
    double sigma_x = 0.0, sigma_y = 0.0;
    long long times_seen = 0;
    char c1 = 0, c2 = 0, c3 = 0, c4 = 0, c5 = 0, c6 = 0;
    fields >> l.id >> c1 >> l.position.x() >> c2 >> l.position.y() >> c3 >> l.radius_meters >> c4 >> sigma_x >> c5 >>
        sigma_y >> c6 >> times_seen;
    std::string rest;
    if (!fields || (fields >> rest) || c1 != ',' || c2 != ',' || c3 != ',' || c4 != ',' || c5 != ',' || c6 != ',')
      throw InputError(path, number, "expected 7 comma-separated fields id,x,y,radius,sigma_x,sigma_y,times_seen");
    if (!(sigma_x > 0.0) || !(sigma_y > 0.0) || !std::isfinite(sigma_x) || !std::isfinite(sigma_y) || times_seen < 0 ||
        !l.position.allFinite() || !std::isfinite(l.radius_meters) || l.id < 0)
      throw InputError(path, number, "a landmark needs finite values, positive sigmas and non-negative id and count");
    // FeatureMap::AddSaved takes what is read here: a positive definite covariance, an id not
    // in the map yet and one after which the next landmark's id still fits in a long.
    const Eigen::Vector2d variances(sigma_x * sigma_x, sigma_y * sigma_y);
    if (!(variances.minCoeff() > 0.0) || !variances.allFinite())
      throw InputError(path, number, "sigma_x and sigma_y must have positive finite squares (variances)");
    if (l.id == std::numeric_limits<long>::max())
      throw InputError(path, number, "id " + std::to_string(l.id) + " leaves no id for a new landmark");
    if (const auto [first, inserted] = line_of_id.emplace(l.id, number); !inserted)
      throw InputError(path, number,
                       "landmark " + std::to_string(l.id) + " is listed twice (first on line " +
                           std::to_string(first->second) + ")");
    l.covariance = variances.asDiagonal();
    l.times_seen = static_cast<std::size_t>(times_seen);
    landmarks.push_back(l);
  }
  if (number == 0) throw InputError(path, 0, "the landmarks file is empty (no header line)");
  return landmarks;
}

void WriteLandmarksCsv(const ramf::FeatureMap& map, const std::string& path) {
  // Each number as the shortest text that reads back to the same double: a resumed session goes
  // on from the saved values, and the largest ones do not round up past the double range.
  std::ostringstream out;
  out << "id,x,y,radius,sigma_x,sigma_y,times_seen\n";
  for (const Landmark& l : map.landmarks()) {
    if (!l.confirmed()) continue;
    out << l.id << ',' << ExactNumber(l.position.x()) << ',' << ExactNumber(l.position.y()) << ','
        << ExactNumber(l.radius_meters) << ',' << ExactNumber(std::sqrt(l.covariance(0, 0))) << ','
        << ExactNumber(std::sqrt(l.covariance(1, 1))) << ',' << l.times_seen << '\n';
  }
  io::WriteFileAtomically(path, out.str());
}

}  // namespace raslam::map_io
