#include "raslam/core/stage.hpp"

#include <chrono>

namespace raslam {

void Stage::CheckInputs(const Frame& /*frame*/) const {}

void Stage::Process(Frame& frame) {
  CheckInputs(frame);
  const auto start = std::chrono::steady_clock::now();
  ProcessFrame(frame);
  timing_.last_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  timing_.total_seconds += timing_.last_seconds;
  ++timing_.calls;
}

Pipeline& Pipeline::Add(std::unique_ptr<Stage> stage) {
  stages_.push_back(std::move(stage));
  return *this;
}

void Pipeline::Process(Frame& frame) {
  for (auto& stage : stages_) stage->Process(frame);
}

std::vector<StageTiming> Pipeline::Timings() const {
  std::vector<StageTiming> timings;
  timings.reserve(stages_.size());
  for (const auto& stage : stages_) timings.push_back(stage->timing());
  return timings;
}

}  // namespace raslam
