#include "raslam/io/staged_outputs.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "raslam/core/errors.hpp"

namespace raslam::io {

StagedOutputs::StagedOutputs(std::string directory) : directory_(std::move(directory)) {
  std::error_code error;
  std::filesystem::create_directories(directory_, error);
  if (error || !std::filesystem::is_directory(directory_))
    throw OutputError(directory_,
                      "cannot create the output directory" + (error ? ": " + error.message() : std::string()));
}

StagedOutputs::~StagedOutputs() {
  if (staging_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(staging_, ignored);
}

std::string StagedOutputs::Stage(const std::string& name) {
  if (staging_.empty()) {
    staging_ = directory_ + "/.raslam-staging." + std::to_string(getpid());
    std::error_code error;
    std::filesystem::create_directory(staging_, error);
    if (error) throw OutputError(staging_, "cannot create the staging folder: " + error.message());
  }
  const std::string staged = staging_ + "/" + name;
  staged_.emplace_back(staged, directory_ + "/" + name);
  return staged;
}

void StagedOutputs::Stage(const std::string& name, const std::function<void(const std::string&)>& write) {
  write(Stage(name));
}

void StagedOutputs::Commit() {
  for (const auto& [temporary, final_path] : staged_) {
    if (std::rename(temporary.c_str(), final_path.c_str()) != 0)
      throw OutputError(final_path, std::string("cannot rename into place: ") + std::strerror(errno));
  }
  staged_.clear();
  std::error_code ignored;
  std::filesystem::remove(staging_, ignored);  // now empty
  staging_.clear();
}

}  // namespace raslam::io
