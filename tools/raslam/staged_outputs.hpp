#pragma once

#include <functional>
#include <string>
#include <vector>

namespace raslam::tool {

/// The outputs of one run, made visible together. `Stage` writes a file under a hidden temporary
/// name in the output directory; `Commit` renames every staged file into place. Destroyed
/// uncommitted (an error on the way), it removes what it staged, so a failed run leaves no file.
class StagedOutputs {
 public:
  /// Creates `directory` if needed; throws OutputError when it cannot.
  explicit StagedOutputs(std::string directory);
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;

  /// Calls `write(temporary_path)`; the writer must create that file or throw.
  void Stage(const std::string& name, const std::function<void(const std::string&)>& write);
  /// Throws OutputError when a rename fails.
  void Commit();

 private:
  std::string directory_;
  std::vector<std::pair<std::string, std::string>> staged_;  ///< temporary path, final path
};

}  // namespace raslam::tool
