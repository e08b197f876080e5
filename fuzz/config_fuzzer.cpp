// libFuzzer harness: the input is a YAML configuration read by pipeline::LoadRunOptions. Options
// that load are written with ToYaml, which must read back to the same text (ToYaml promises the
// same options). InputError is the parser's answer to bad input; anything else escaping, a crash
// or a sanitizer report is a finding.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_input.hpp"
#include "raslam/core/errors.hpp"
#include "raslam/pipeline/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = raslam::fuzz::ScratchFolder() + "/config.yaml";
  static const std::string copy = raslam::fuzz::ScratchFolder() + "/copy.yaml";
  raslam::fuzz::WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  raslam::pipeline::RunOptions options;
  try {
    options = raslam::pipeline::LoadRunOptions(path);
  } catch (const raslam::InputError&) {
    return 0;
  }
  const std::string yaml = raslam::pipeline::ToYaml(options);
  raslam::fuzz::WriteBytes(copy, yaml);
  if (raslam::pipeline::ToYaml(raslam::pipeline::LoadRunOptions(copy)) != yaml) std::abort();
  return 0;
}
