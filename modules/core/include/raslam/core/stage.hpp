#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "raslam/core/frame.hpp"

namespace raslam {

/// Wall time spent in one stage.
struct StageTiming {
  std::string name;
  std::size_t calls = 0;
  double total_seconds = 0.0;
  double last_seconds = 0.0;  ///< the most recent call
};

/// One step of the per-scan pipeline. `Process` is the public, non-virtual entry point: it checks
/// what the stage needs, times it, and calls the protected hook `ProcessFrame` that does the work.
/// Stages are thin adapters over typed components; the logic lives in the components.
class Stage {
 public:
  explicit Stage(std::string name) : timing_{std::move(name), 0, 0.0, 0.0} {}
  virtual ~Stage() = default;
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;

  void Process(Frame& frame);

  const std::string& name() const { return timing_.name; }
  const StageTiming& timing() const { return timing_; }

 protected:
  /// Throws std::logic_error when the frame lacks what this stage needs. Default: accepts all.
  virtual void CheckInputs(const Frame& frame) const;
  virtual void ProcessFrame(Frame& frame) = 0;

 private:
  StageTiming timing_;
};

/// Stages run in order on every frame; a mode of the tool is one pipeline.
class Pipeline {
 public:
  Pipeline& Add(std::unique_ptr<Stage> stage);
  void Process(Frame& frame);

  std::vector<StageTiming> Timings() const;
  const std::vector<std::unique_ptr<Stage>>& stages() const { return stages_; }

 private:
  std::vector<std::unique_ptr<Stage>> stages_;
};

}  // namespace raslam
