// Runs a libFuzzer harness without libFuzzer, for the ctests fuzz_corpus.<name> that replay the
// committed corpora (fuzz/corpus/<name>/: seeds and every past finding) in the normal and the
// sanitizer builds.
//
//   fuzz_replay_<name> PATH...
//
// Each PATH is a file, or a directory whose regular files (not its subdirectories) are taken in
// name order. LLVMFuzzerInitialize, when the harness has one, runs first; then each input goes
// once to LLVMFuzzerTestOneInput, in a buffer of exactly its size as libFuzzer gives it (so
// AddressSanitizer sees a read past its end). The harnesses' scratch files go to a folder made
// here (TMPDIR) and removed at the end.
//
// Prints each input before running it, so that the last one printed is the one that aborted or
// crashed the process, and then how many ran. Exits 1 when an exception escaped the harness for
// some input (each is named, the others still run), when a PATH cannot be read, or when the
// PATHs hold no input at all; a harness that aborts (a failed check, a sanitizer report) or
// crashes ends the process with that signal.

#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
// Optional, as in libFuzzer: called once before the first input.
extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace {

namespace fs = std::filesystem;

// The inputs PATH stands for; false when it is neither a file nor a readable directory.
bool CollectInputs(const fs::path& path, std::vector<fs::path>* inputs) {
  std::error_code error;
  if (fs::is_regular_file(path, error)) {
    inputs->push_back(path);
    return true;
  }
  if (!fs::is_directory(path, error)) return false;
  std::vector<fs::path> files;
  for (fs::directory_iterator entry(path, error), end; !error && entry != end; entry.increment(error)) {
    if (entry->is_regular_file(error)) files.push_back(entry->path());
  }
  if (error) return false;
  std::sort(files.begin(), files.end());
  inputs->insert(inputs->end(), files.begin(), files.end());
  return true;
}

bool ReadFile(const fs::path& path, std::string* bytes) {
  std::ifstream in(path, std::ios::binary);
  bytes->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

// A folder under the system's temporary folder for the harness's scratch files.
std::string MakeScratchFolder() {
  std::string pattern = (fs::temp_directory_path() / "raslam-fuzz-replay-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) return std::string();
  return pattern;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE_OR_DIRECTORY...\n", argv[0]);
    return 1;
  }
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    if (!CollectInputs(argv[i], &inputs)) {
      std::fprintf(stderr, "fuzz_replay: %s is neither a file nor a readable directory\n", argv[i]);
      return 1;
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "fuzz_replay: no inputs in the paths given\n");
    return 1;
  }
  const std::string scratch = MakeScratchFolder();
  if (scratch.empty() || ::setenv("TMPDIR", scratch.c_str(), 1) != 0) {
    std::fprintf(stderr, "fuzz_replay: cannot make a scratch folder: %s\n", std::strerror(errno));
    return 1;
  }

  if (LLVMFuzzerInitialize != nullptr) LLVMFuzzerInitialize(&argc, &argv);
  std::size_t failures = 0;
  for (const fs::path& input : inputs) {
    std::string bytes;
    if (!ReadFile(input, &bytes)) {
      std::fprintf(stderr, "fuzz_replay: cannot read %s\n", input.c_str());
      ++failures;
      continue;
    }
    std::printf("fuzz_replay: %s (%zu bytes)\n", input.c_str(), bytes.size());
    std::fflush(stdout);
    const auto data = std::make_unique<std::uint8_t[]>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), data.get());
    try {
      LLVMFuzzerTestOneInput(data.get(), bytes.size());
    } catch (const std::exception& error) {
      std::fprintf(stderr, "fuzz_replay: %s: an exception escaped the harness: %s\n", input.c_str(), error.what());
      ++failures;
    } catch (...) {
      std::fprintf(stderr, "fuzz_replay: %s: an exception of unknown type escaped the harness\n", input.c_str());
      ++failures;
    }
  }
  std::error_code ignored;
  fs::remove_all(scratch, ignored);
  std::printf("fuzz_replay: ran %zu inputs, %zu failed\n", inputs.size(), failures);
  return failures == 0 ? 0 : 1;
}
