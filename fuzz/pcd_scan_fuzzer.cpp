// libFuzzer harness: the input is one PCD scan read by io::ReadPcdScan (which checks the header
// before PCL reads the file). The points of a scan that reads are written back with
// io::WritePcdScan and read again, which must give the same points. InputError is the parser's
// answer to bad input; anything else escaping, a crash or a sanitizer report is a finding.

#include <pcl/console/print.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/pcd_scan.hpp"

// PCL's messages about each malformed file would flood the fuzzer's log.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/scan.pcd";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.pcd";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  raslam::io::Points2f points;
  try {
    points = raslam::io::ReadPcdScan(path);
  } catch (const raslam::InputError&) {
    return 0;
  }
  raslam::io::WritePcdScan(copy, points);
  const raslam::io::Points2f back = raslam::io::ReadPcdScan(copy);
  if (back.size() != points.size()) std::abort();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (back[i].x() != points[i].x() || back[i].y() != points[i].y()) std::abort();
  }
  return 0;
}
