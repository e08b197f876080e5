#pragma once

// Helpers shared by the harnesses: the fuzzed bytes go into files the parsers read by path.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

namespace raslam::fuzz {

/// A folder of this process, made once under $TMPDIR (or /tmp) and reused for every input.
/// bench/fuzz points TMPDIR at its own work folder and removes it afterwards.
inline const std::string& ScratchFolder() {
  static const std::string folder = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/raslam-fuzz-" +
                          std::to_string(::getpid()) + "-XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (::mkdtemp(buffer.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    return std::string(buffer.data());
  }();
  return folder;
}

/// Replaces the file's contents with `bytes`. An I/O failure here is the harness's, so it aborts.
/// POSIX calls rather than an ofstream, whose 8 KiB buffer each input would allocate.
inline void WriteBytes(const std::string& path, std::string_view bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) std::abort();
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t written = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (written <= 0) std::abort();
    done += static_cast<std::size_t>(written);
  }
  if (::close(fd) != 0) std::abort();
}

/// The input split at lines that read exactly "%%" into at most `parts` parts (the last part keeps
/// any further separators); missing parts are empty.
inline std::vector<std::string_view> SplitParts(const std::uint8_t* data, std::size_t size, std::size_t parts) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> out;
  while (out.size() + 1 < parts) {
    std::size_t at = std::string_view::npos;
    if (rest.substr(0, 3) == "%%\n") {
      at = 0;
    } else if (const std::size_t found = rest.find("\n%%\n"); found != std::string_view::npos) {
      at = found + 1;
    }
    if (at == std::string_view::npos) break;
    out.push_back(rest.substr(0, at));
    rest.remove_prefix(at + 3);
  }
  out.push_back(rest);
  out.resize(parts);
  return out;
}

}  // namespace raslam::fuzz
