#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "raslam/core/frame.hpp"
#include "raslam/core/pose2.hpp"
#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::loop_closure::internal {

/// An occupancy grid rebuilt from placed scans in the order they are added, either a few at a
/// time on the caller's thread (Step) or on a worker thread of its own. Either way the grid that
/// Finish returns is the same: every scan inserted in order, the likelihood field computed once.
class MapRebuild {
 public:
  MapRebuild(const grid::OccupancyGridOptions& options, bool on_worker_thread);
  ~MapRebuild();
  MapRebuild(const MapRebuild&) = delete;
  MapRebuild& operator=(const MapRebuild&) = delete;

  /// Queues a scan with its laser's pose in the rebuilt grid's frame.
  void Add(LaserScan scan, const Pose2& map_from_laser);
  /// Without a worker thread: inserts up to `count` queued scans now. With one: nothing.
  void Step(std::size_t count);
  /// Inserts whatever is still queued (waiting for the worker), computes the likelihood field
  /// and swaps the rebuilt grid into `grid`. Rethrows what an insertion threw. Call once.
  void FinishInto(grid::OccupancyGrid& grid);

 private:
  struct Placed {
    LaserScan scan;
    Pose2 map_from_laser;
  };
  void Work();
  /// Inserts the oldest queued scan (the caller holds no lock); false when the queue was empty.
  bool InsertNext();

  grid::OccupancyGrid grid_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Placed> queue_;
  bool closing_ = false;
  bool busy_ = false;
  std::exception_ptr error_;
  std::thread worker_;
};

}  // namespace raslam::loop_closure::internal
