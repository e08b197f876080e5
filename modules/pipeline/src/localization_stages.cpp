#include <optional>
#include <stdexcept>

#include "raslam/pipeline/stages.hpp"

namespace raslam::pipeline {

RelocalizationStage::RelocalizationStage(std::shared_ptr<relocalization::MapTracker> tracker)
    : Stage("relocalization"), tracker_(std::move(tracker)) {
  if (!tracker_) throw std::invalid_argument("RelocalizationStage needs a map tracker");
}

void RelocalizationStage::ProcessFrame(Frame& frame) { tracker_->Track(frame); }

}  // namespace raslam::pipeline
