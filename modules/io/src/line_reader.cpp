#include "raslam/io/line_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>

#include "raslam/core/errors.hpp"

namespace raslam::io {
namespace {

// zlib allocates its read buffer and twice that for the inflated data when the first line is
// read. Large logs read faster through 128 KiB; a file smaller than that gets a buffer of its own
// size (at least zlib's default 8 KiB), so reading a small file does not allocate 384 KiB.
constexpr std::uintmax_t kMinGzBufferBytes = 8 * 1024;
constexpr std::uintmax_t kMaxGzBufferBytes = 128 * 1024;

unsigned GzBufferBytes(int fd) {
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) return kMaxGzBufferBytes;
  return static_cast<unsigned>(
      std::clamp(static_cast<std::uintmax_t>(status.st_size), kMinGzBufferBytes, kMaxGzBufferBytes));
}

// Control bytes other than whitespace never occur in a text file.
bool IsBinary(unsigned char c) {
  return (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\v' && c != '\f') || c == 0x7f;
}

std::string BinaryMessage(unsigned char c, std::size_t column) {
  char text[64];
  std::snprintf(text, sizeof text, "binary data: byte 0x%02x at column %zu", c, column);
  return text;
}

}  // namespace

LineReader::LineReader(std::string path, std::size_t max_line_bytes)
    : path_(std::move(path)), max_line_bytes_(max_line_bytes) {
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path_, 0, std::string("cannot open: ") + std::strerror(errno));
  file_ = gzdopen(fd, "rb");
  if (file_ == nullptr) {
    ::close(fd);
    throw InputError(path_, 0, "cannot open: out of memory");
  }
  gzbuffer(file_, GzBufferBytes(fd));
}

LineReader::~LineReader() { gzclose(file_); }

bool LineReader::ReadLine() {
  line_.clear();
  bool read_any = false;
  for (;;) {
    // gzgets ends what it copied with one NUL; the non-zero filling after it shows where the data
    // ends even when the data holds NUL bytes itself.
    std::memset(chunk_.data(), 1, chunk_.size());
    if (gzgets(file_, chunk_.data(), static_cast<int>(chunk_.size())) == nullptr) {
      CheckStream();
      break;
    }
    read_any = true;
    const auto* end = static_cast<const char*>(memrchr(chunk_.data(), '\0', chunk_.size()));
    const std::size_t copied = static_cast<std::size_t>(end - chunk_.data());
    const bool line_end = copied > 0 && chunk_[copied - 1] == '\n';
    const std::size_t size = line_end ? copied - 1 : copied;
    for (std::size_t i = 0; i < size; ++i) {
      if (IsBinary(static_cast<unsigned char>(chunk_[i]))) {
        throw InputError(path_, line_number_ + 1,
                         BinaryMessage(static_cast<unsigned char>(chunk_[i]), line_.size() + i + 1));
      }
    }
    if (line_.size() + size > max_line_bytes_) {
      throw InputError(path_, line_number_ + 1, "line longer than " + std::to_string(max_line_bytes_) + " bytes");
    }
    line_.append(chunk_.data(), size);
    if (line_end) break;
    if (copied < chunk_.size() - 1) {  // a short read without a line end: the end of the data
      CheckStream();
      break;
    }
  }
  if (!read_any) return false;
  ++line_number_;
  return true;
}

// At the end of the data: a truncated or corrupt gzip stream, or a failed read, is an error.
void LineReader::CheckStream() {
  int code = Z_OK;
  const char* message = gzerror(file_, &code);
  if (code == Z_OK || code == Z_STREAM_END) return;
  if (code == Z_ERRNO) {
    throw InputError(path_, line_number_ == 0 ? 0 : line_number_ + 1,
                     std::string("cannot read: ") + std::strerror(errno));
  }
  throw InputError(path_, line_number_ + 1, std::string("corrupt gzip data: ") + message);
}

}  // namespace raslam::io
