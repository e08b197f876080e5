// libFuzzer harness: the input is a TUM trajectory read by io::ReadTum; a trajectory that reads is
// written back with io::WriteTum and read again, which must give the same timestamps. InputError
// (and OutputError for a pose WriteTum refuses) is the answer to bad input; anything else
// escaping, a crash or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/trajectory.tum";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.tum";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  raslam::Trajectory trajectory;
  try {
    trajectory = raslam::io::ReadTum(path);
  } catch (const raslam::InputError&) {
    return 0;
  }
  try {
    raslam::io::WriteTum(copy, trajectory);
  } catch (const raslam::OutputError&) {
    return 0;  // e.g. a pose whose x overflows to infinity is not written
  }
  const raslam::Trajectory again = raslam::io::ReadTum(copy);
  if (again.size() != trajectory.size()) std::abort();
  for (std::size_t i = 0; i < again.size(); ++i) {
    if (again[i].timestamp != trajectory[i].timestamp) std::abort();
  }
  return 0;
}
