// libFuzzer harness for the Victoria Park reader, which reads a folder. The input is split at
// lines reading exactly "%%" into four files (each plain text or gzip):
//   original_mat/aa3_dr.txt.gz %% derived/rfsslam_measurements.dat.gz %%
//   derived/rfsslam_inputs.dat.gz %% original_mat/aa3_gpsx.txt.gz
// VictoriaParkReader streams the first three to the end, ReadVictoriaParkGps reads the fourth.
// InputError is the readers' answer to bad input; anything else escaping, a crash or a sanitizer
// report is a finding.

#include <sys/stat.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/victoria_park_reader.hpp"

namespace {

const std::string& Folder() {
  static const std::string folder = [] {
    const std::string root = raslam::fuzz::ScratchFolder() + "/victoria_park";
    for (const std::string& dir : {root, root + "/original_mat", root + "/derived"}) {
      ::mkdir(dir.c_str(), 0700);
    }
    return root;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kFiles[] = {"original_mat/aa3_dr.txt.gz", "derived/rfsslam_measurements.dat.gz",
                                       "derived/rfsslam_inputs.dat.gz", "original_mat/aa3_gpsx.txt.gz"};
  const std::vector<std::string_view> parts = raslam::fuzz::SplitParts(data, size, 4);
  for (std::size_t i = 0; i < 4; ++i) raslam::fuzz::WriteBytes(Folder() + "/" + kFiles[i], parts[i]);
  try {
    raslam::io::VictoriaParkReader reader(Folder());
    raslam::Frame frame;
    while (reader.Next(frame)) {
    }
  } catch (const raslam::InputError&) {
  }
  try {
    raslam::io::ReadVictoriaParkGps(Folder() + "/" + kFiles[3]);
  } catch (const raslam::InputError&) {
  }
  return 0;
}
