// libFuzzer harness: the input is a g2o pose graph (plain text or gzip) read by
// loop_closure::ReadG2o. InputError is the parser's answer to bad input; anything else escaping,
// a crash or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/loop_closure/g2o_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/graph.g2o";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    raslam::loop_closure::ReadG2o(path);
  } catch (const raslam::InputError&) {
  }
  return 0;
}
