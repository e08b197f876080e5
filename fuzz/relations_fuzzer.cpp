// libFuzzer harness: the input is a relations file (`t1 t2 x y z roll pitch yaw` lines) read by
// io::ReadRelations. InputError is the parser's answer to bad input; anything else escaping, a
// crash or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/input.relations";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    raslam::io::ReadRelations(path);
  } catch (const raslam::InputError&) {
  }
  return 0;
}
