#pragma once

#include <functional>
#include <string>
#include <vector>

namespace raslam::io {

/// The outputs of one run, made visible together. Files are written into a hidden staging folder
/// inside the output directory, under their final names (so a map YAML can name its image);
/// `Commit` renames every staged file into place. Destroyed uncommitted (an error on the way), it
/// removes what it staged, so a failed run leaves no file.
class StagedOutputs {
 public:
  /// Creates `directory` if needed; throws OutputError when it cannot.
  explicit StagedOutputs(std::string directory);
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  /// Registers `name` and returns the path to write it to before Commit.
  std::string Stage(const std::string& name);
  /// Calls `write(staged_path)`; the writer must create that file or throw.
  void Stage(const std::string& name, const std::function<void(const std::string&)>& write);
  /// Throws OutputError when a rename fails.
  void Commit();

 private:
  std::string directory_;
  std::string staging_;                                      ///< the hidden folder, created on the first Stage
  std::vector<std::pair<std::string, std::string>> staged_;  ///< temporary path, final path
};

}  // namespace raslam::io
