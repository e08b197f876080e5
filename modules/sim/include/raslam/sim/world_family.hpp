#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "raslam/sim/world.hpp"

namespace raslam::sim {

/// The families of procedurally generated worlds. Coordinates are metres, x east, y north, and
/// every world lies in [0, width] x [0, height].
enum class WorldKind {
  /// One office floor: a ring of 2 m corridors along the outer walls and, on the north side, in
  /// front of a band of rooms; cross corridors split the core into blocks of rooms. The south
  /// corridor has no opening on either side for at least 40 m. Every north room has two doors
  /// onto the corridor; the route goes in by one and out by the other in at least three of them.
  kOffice,
  /// An open park: trees (round pillars of radius 0.1 to 0.5 m) around a path loop, benches
  /// beside the path, a pavilion the path runs through, and a fence along the south boundary and
  /// part of the west one. About half of a laser's returns along the path come from trees.
  kPark,
  /// A campus inside a boundary wall: two or three buildings, each with a ring corridor entered
  /// by two doors from a tree-lined yard between the buildings. The route drives the yard and
  /// goes into every building by one door, around its ring and out by the other.
  kCampus,
};

/// Sizes a kind accepts, in metres (SizeRangeOf).
struct SizeRange {
  double min_width_meters = 0.0;
  double max_width_meters = 0.0;
  double min_height_meters = 0.0;
  double max_height_meters = 0.0;
};

/// Office: width 45-80, height 40-80 (the featureless corridor runs along the width, between the
/// 2 m corridors at its ends, and is to be 40 m or more). Park: 60-100 either way. Campus: width
/// 70-100, height 60-80 (larger campuses would make a lap longer than 400 m). Throws
/// std::invalid_argument for a value that is not a WorldKind.
SizeRange SizeRangeOf(WorldKind kind);

struct WorldSpec {
  WorldKind kind = WorldKind::kOffice;
  std::uint32_t seed = 1;
  double width_meters = 80.0;   ///< x extent; the default suits every kind
  double height_meters = 60.0;  ///< y extent; the default suits every kind
  int laps = 2;                 ///< times the main loop is driven, every second time reversed
};

struct GeneratedWorld {
  World world;
  /// Waypoints for Simulator: straight legs, turns on the spot. The main loop (150-400 m, closed:
  /// it ends where it starts) driven spec.laps times, the 2nd, 4th, ... lap in reverse. Every
  /// point of every leg is at least 0.4 m from every wall and pillar surface; consecutive
  /// waypoints differ.
  std::vector<Eigen::Vector2d> route;
  double lap_length_meters = 0.0;
  /// Floors of the rooms, walls along their edges: the office's rooms, the campus buildings'.
  std::vector<Eigen::AlignedBox2d> rooms;
  /// Outer walls of the buildings: the office floor, the park's pavilion, the campus buildings.
  std::vector<Eigen::AlignedBox2d> buildings;
  /// One line: kind, seed, size, lap and route length, counts of walls, pillars, rooms, buildings.
  std::string description;
};

/// The world and route of `spec`, a pure function of it: the same spec gives the same world and
/// route on every compiler and standard library (the random draws do not use std distributions).
/// Throws std::invalid_argument naming the field for a kind that is not a WorldKind, a size
/// outside SizeRangeOf(kind) or laps < 2.
GeneratedWorld MakeWorld(const WorldSpec& spec);

/// "office", "park" or "campus"; throws std::invalid_argument for a value that is not a WorldKind.
const char* WorldKindName(WorldKind kind);

/// Sum of the leg lengths, metres; 0 for fewer than two waypoints.
double PathLengthMeters(const std::vector<Eigen::Vector2d>& route);

}  // namespace raslam::sim
