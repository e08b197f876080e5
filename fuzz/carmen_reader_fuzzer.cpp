// libFuzzer harness: the input is a CARMEN log (plain text or gzip) read to the end by CarmenReader,
// once with the front laser and odometry, once with the rear laser and without odometry.
// InputError is the parser's answer to bad input; anything else escaping, a crash or a sanitizer
// report is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/carmen_reader.hpp"

namespace {

void ReadAll(const std::string& path, const raslam::io::CarmenReaderOptions& options) {
  try {
    raslam::io::CarmenReader reader(path, options);
    raslam::Frame frame;
    while (reader.Next(frame)) {
    }
  } catch (const raslam::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/log.clf";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  ReadAll(path, {});
  raslam::io::CarmenReaderOptions rear;
  rear.laser_id = 2;
  rear.use_odometry = false;
  ReadAll(path, rear);
  return 0;
}
