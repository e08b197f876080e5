#include "staged_outputs.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "raslam/core/errors.hpp"

namespace raslam::tool {

StagedOutputs::StagedOutputs(std::string directory) : directory_(std::move(directory)) {
  std::error_code error;
  std::filesystem::create_directories(directory_, error);
  if (error || !std::filesystem::is_directory(directory_))
    throw OutputError(directory_, "cannot create the output directory" +
                                      (error ? ": " + error.message() : std::string()));
}

StagedOutputs::~StagedOutputs() {
  for (const auto& [temporary, final_path] : staged_) std::remove(temporary.c_str());
}

void StagedOutputs::Stage(const std::string& name, const std::function<void(const std::string&)>& write) {
  const std::string final_path = directory_ + "/" + name;
  const std::string temporary = directory_ + "/." + name + ".staged." + std::to_string(getpid());
  staged_.emplace_back(temporary, final_path);
  write(temporary);
}

void StagedOutputs::Commit() {
  for (const auto& [temporary, final_path] : staged_) {
    if (std::rename(temporary.c_str(), final_path.c_str()) != 0)
      throw OutputError(final_path, std::string("cannot rename into place: ") + std::strerror(errno));
  }
  staged_.clear();
}

}  // namespace raslam::tool
