#include "map_rebuild.hpp"

#include <utility>

namespace raslam::loop_closure::internal {

MapRebuild::MapRebuild(const grid::OccupancyGridOptions& options, bool on_worker_thread) : grid_(options) {
  grid_.DeferDistanceField(true);
  if (on_worker_thread) worker_ = std::thread([this] { Work(); });
}

MapRebuild::~MapRebuild() {
  if (!worker_.joinable()) return;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
    queue_.clear();
  }
  changed_.notify_all();
  worker_.join();
}

void MapRebuild::Add(LaserScan scan, const Pose2& map_from_laser) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back({std::move(scan), map_from_laser});
  }
  changed_.notify_all();
}

bool MapRebuild::InsertNext() {
  Placed next;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.empty() || error_) return false;
    next = std::move(queue_.front());
    queue_.pop_front();
    busy_ = true;
  }
  try {
    grid_.InsertScan(next.scan, next.map_from_laser);
  } catch (...) {
    const std::lock_guard<std::mutex> lock(mutex_);
    error_ = std::current_exception();
  }
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    busy_ = false;
  }
  changed_.notify_all();
  return true;
}

void MapRebuild::Step(std::size_t count) {
  if (worker_.joinable()) return;
  for (std::size_t i = 0; i < count && InsertNext(); ++i) {
  }
}

void MapRebuild::Work() {
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return closing_ || (!queue_.empty() && !error_); });
      if (closing_ && (queue_.empty() || error_)) return;
    }
    InsertNext();
  }
}

void MapRebuild::FinishInto(grid::OccupancyGrid& grid) {
  if (worker_.joinable()) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return (queue_.empty() && !busy_) || error_; });
      closing_ = true;
    }
    changed_.notify_all();
    worker_.join();
  } else {
    while (InsertNext()) {
    }
  }
  if (error_) std::rethrow_exception(error_);
  grid_.DeferDistanceField(false);
  grid.Swap(grid_);
}

}  // namespace raslam::loop_closure::internal
