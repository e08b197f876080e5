#pragma once

#include <ostream>

#include "raslam/grid/occupancy_grid.hpp"

namespace raslam::grid {

// For GoogleTest's messages.
inline void PrintTo(Occupancy occupancy, std::ostream* os) {
  *os << (occupancy == Occupancy::kFree ? "kFree" : occupancy == Occupancy::kOccupied ? "kOccupied" : "kUnknown");
}

}  // namespace raslam::grid
