#pragma once

#include <fstream>
#include <string>

namespace raslam::io {

/// An output file that appears under its name only when complete: writes go to a temporary file in
/// the same directory, and `Commit()` flushes, checks and renames it into place. A file that is
/// destroyed uncommitted removes its temporary, so a failed run leaves nothing behind.
class AtomicFile {
 public:
  /// Throws OutputError when the temporary file cannot be created.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return stream_; }
  /// Throws OutputError when a write failed (full disk) or the rename failed.
  void Commit();

 private:
  std::string path_;
  std::string temporary_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

/// Writes `contents` to `path` atomically. Throws OutputError.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace raslam::io
