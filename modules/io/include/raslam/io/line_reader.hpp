#pragma once

// The lines of a gzip or plain text file, for the log and data readers (CARMEN, Victoria Park,
// g2o pose graphs).

#include <array>
#include <cstddef>
#include <string>

struct gzFile_s;  // zlib's file handle; zlib stays out of this header

namespace raslam::io {

/// Reads a gzip-compressed or plain text file (zlib reads both) line by line. Errors are
/// InputErrors naming the file and line: a file that cannot be opened or read, a truncated or
/// corrupt gzip stream, a control byte other than whitespace (binary data), a line longer than
/// `max_line_bytes`.
class LineReader {
 public:
  LineReader(std::string path, std::size_t max_line_bytes);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  /// Reads the next line, without its line end, into line(); returns false at the end of the file.
  bool ReadLine();

  const std::string& line() const { return line_; }
  /// 1-based number of the line in line(); 0 before the first.
  std::size_t line_number() const { return line_number_; }
  const std::string& path() const { return path_; }

 private:
  static constexpr std::size_t kChunkBytes = 4096;  // one gzgets call; longer lines take several
  void CheckStream();

  std::string path_;
  std::size_t max_line_bytes_;
  gzFile_s* file_ = nullptr;
  std::array<char, kChunkBytes> chunk_{};
  std::string line_;
  std::size_t line_number_ = 0;
};

}  // namespace raslam::io
