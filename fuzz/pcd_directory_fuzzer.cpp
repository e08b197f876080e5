// libFuzzer harness for io::PcdDirectoryReader, which reads a directory. The input is split at
// lines reading exactly "%%" into four files of the directory:
//   times.txt %% odometry.tum %% 1.5.pcd %% 2.25.pcd
// an empty part meaning no such file (no times.txt: the times come from the PCD file names).
// Every frame is read, and the reader's promises are checked: as many frames as scans, in time
// order when the times come from the names, none with more beams than max_beams or a non-finite
// angle. InputError is the reader's answer to bad input; anything else escaping, a crash or a
// sanitizer report is a finding.

#include <pcl/console/print.h>
#include <sys/stat.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/pcd_directory_reader.hpp"

namespace {

const std::string& Directory() {
  static const std::string directory = [] {
    const std::string path = raslam::fuzz::ScratchFolder() + "/scans";
    ::mkdir(path.c_str(), 0700);
    return path;
  }();
  return directory;
}

void ReadAll(const std::string& directory) {
  const raslam::io::PcdDirectoryReaderOptions options;
  try {
    raslam::io::PcdDirectoryReader reader(directory, options);
    raslam::Frame frame;
    double previous_seconds = 0.0;
    while (reader.Next(frame)) {
      const raslam::LaserScan& scan = frame.scan;
      if (scan.ranges_meters.size() > options.max_beams) std::abort();
      if (!std::isfinite(scan.angle_min_radians) || !std::isfinite(scan.angle_increment_radians)) std::abort();
      if (!reader.stats().times_from_file && frame.index > 0 && frame.time_seconds < previous_seconds) {
        std::abort();
      }
      previous_seconds = frame.time_seconds;
    }
    if (reader.stats().frames != reader.stats().scans) std::abort();
  } catch (const raslam::InputError&) {
  }
}

}  // namespace

// PCL's messages about each malformed file would flood the fuzzer's log.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kFiles[] = {"times.txt", "odometry.tum", "1.5.pcd", "2.25.pcd"};
  const std::vector<std::string_view> parts = raslam::fuzz::SplitParts(data, size, 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string path = Directory() + "/" + kFiles[i];
    if (parts[i].empty()) {
      std::remove(path.c_str());
    } else {
      raslam::fuzz::WriteBytes(path, parts[i]);
    }
  }
  ReadAll(Directory());
  return 0;
}
