// libFuzzer harness: the input is a landmarks.csv (read with map.bt by `raslam run --resume DIR`)
// read by map_io::ReadLandmarksCsv. The landmarks of a file that reads are added to a FeatureMap with
// AddSaved, as the resumed run adds them, which must take every one; the map is written with
// WriteLandmarksCsv and read again, which must give the same ids and counts in the same order.
// InputError is the parser's answer to bad input; anything else escaping, a crash or a sanitizer
// report is a finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/map_io/landmarks_csv.hpp"
#include "raslam/ramf/feature_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/landmarks.csv";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.csv";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  std::vector<raslam::ramf::Landmark, Eigen::aligned_allocator<raslam::ramf::Landmark>> landmarks;
  try {
    landmarks = raslam::map_io::ReadLandmarksCsv(path);
  } catch (const raslam::InputError&) {
    return 0;
  }
  raslam::ramf::FeatureMap map;
  for (const raslam::ramf::Landmark& landmark : landmarks) map.AddSaved(landmark);
  raslam::map_io::WriteLandmarksCsv(map, copy);
  const auto back = raslam::map_io::ReadLandmarksCsv(copy);
  if (back.size() != landmarks.size()) std::abort();
  for (std::size_t i = 0; i < back.size(); ++i) {
    if (back[i].id != landmarks[i].id || back[i].times_seen != landmarks[i].times_seen) std::abort();
  }
  return 0;
}
