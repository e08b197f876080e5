#include "raslam/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "raslam/core/errors.hpp"

namespace raslam::io {
namespace {

std::string CannotWrite(int error) {
  return std::string("cannot write: ") + (error != 0 ? std::strerror(error) : "stream error");
}

// Forces the data to the disk, so that a crash after the rename cannot leave an empty file.
int SyncFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int error = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  // Some file systems (pipes, /proc) cannot sync; that is no write failure.
  return error == EINVAL || error == EROFS ? 0 : error;
}

}  // namespace

AtomicFile::AtomicFile(std::string path)
    : path_(std::move(path)), temporary_path_(path_ + ".tmp." + std::to_string(::getpid())) {
  errno = 0;
  stream_.open(temporary_path_, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!stream_.is_open()) throw OutputError(path_, CannotWrite(errno));
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  stream_.close();
  std::remove(temporary_path_.c_str());
}

void AtomicFile::Commit() {
  if (committed_) throw std::logic_error("AtomicFile::Commit called twice for " + path_);
  // A write that failed earlier left its errno (ENOSPC, EFBIG) unless something else ran since.
  if (!stream_) throw OutputError(path_, CannotWrite(errno));
  errno = 0;
  stream_.flush();
  if (!stream_) throw OutputError(path_, CannotWrite(errno));
  errno = 0;
  stream_.close();
  if (stream_.fail()) throw OutputError(path_, CannotWrite(errno));
  if (const int error = SyncFile(temporary_path_); error != 0) {
    throw OutputError(path_, CannotWrite(error));
  }
  if (std::rename(temporary_path_.c_str(), path_.c_str()) != 0) {
    throw OutputError(path_, std::string("cannot rename ") + temporary_path_ + ": " + std::strerror(errno));
  }
  committed_ = true;
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFile file(path);
  file.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  file.Commit();
}

}  // namespace raslam::io
