#include "raslam/loop_closure/loop_closer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "raslam/core/require.hpp"
#include "raslam/loop_closure/seen_walls.hpp"
#include "raslam/registration/motion.hpp"

namespace raslam::loop_closure {
namespace {

constexpr const char* kOptions = "LoopCloserOptions";

// The covariance of g2o's edge error t2v(Z⁻¹ X) for a relative pose whose plain coordinates
// (x, y in the frame of `from`, θ) have covariance `c`: the translation part rotated into Z's
// own frame.
Eigen::Matrix3d ErrorCovariance(const Pose2& measurement, const Eigen::Matrix3d& c) {
  Eigen::Matrix3d j = Eigen::Matrix3d::Identity();
  j.topLeftCorner<2, 2>() = measurement.rotation().transpose();
  return j * c * j.transpose();
}

Eigen::Matrix3d Information(const Eigen::Matrix3d& covariance) {
  Eigen::Matrix3d c = 0.5 * (covariance + covariance.transpose());
  // Floors keep the information finite: 1 mm and 0.001 rad.
  c(0, 0) = std::max(c(0, 0), 1e-6);
  c(1, 1) = std::max(c(1, 1), 1e-6);
  c(2, 2) = std::max(c(2, 2), 1e-6);
  Eigen::Matrix3d information = c.inverse();
  return 0.5 * (information + information.transpose());
}

// Every k-th point, so that at most max_points are matched.
std::size_t Stride(std::size_t points, std::size_t max_points) {
  return std::max<std::size_t>(1, (points + max_points - 1) / max_points);
}

}  // namespace

registration::IcpOptions LoopCloserOptions::StrictIcp() {
  registration::IcpOptions icp;
  // The initial guess of a loop can be metres off: a wide first gate, then the usual one.
  icp.coarse_correspondence_distance_meters = 1.5;
  icp.max_correspondence_distance_meters = 0.3;
  icp.max_iterations = 40;
  // Stricter acceptance than frame-to-frame matching: most of the scan must lie on the old map.
  icp.inlier_distance_meters = 0.1;
  icp.min_inlier_fraction = 0.6;
  icp.max_fitness_square_meters = 0.003;
  return icp;
}

OptimizerOptions LoopCloserOptions::RobustOptimizer() {
  OptimizerOptions optimizer;
  optimizer.algorithm = Algorithm::kLevenbergMarquardt;
  optimizer.kernel = RobustKernel::kCauchy;
  optimizer.kernel_width = 3.0;  // Mahalanobis units: a consistent edge has √χ² ≈ √3
  optimizer.max_iterations = 30;
  optimizer.relative_chi_square_tolerance = 1e-6;
  return optimizer;
}

LoopCloser::LoopCloser(const LoopCloserOptions& options) : options_(options) {
  const LoopCloserOptions& o = options_;
  RequireOption(kOptions, o.keyframe_distance_meters > 0.0, "keyframe_distance_meters", "> 0");
  RequireOption(kOptions, o.keyframe_rotation_radians > 0.0, "keyframe_rotation_radians", "> 0");
  RequireOption(kOptions, o.search_radius_meters > 0.0, "search_radius_meters", "> 0");
  RequireOption(kOptions, o.drift_per_meter >= 0.0, "drift_per_meter", ">= 0");
  RequireOption(kOptions, o.max_search_radius_meters >= o.search_radius_meters, "max_search_radius_meters",
                ">= search_radius_meters");
  RequireOption(kOptions, o.min_path_separation_meters >= 0.0, "min_path_separation_meters", ">= 0");
  RequireOption(kOptions, o.max_candidates >= 1, "max_candidates", ">= 1");
  RequireOption(kOptions, o.max_points_per_scan >= 1, "max_points_per_scan", ">= 1");
  RequireOption(kOptions, o.search_every_keyframes >= 1, "search_every_keyframes", ">= 1");
  RequireOption(kOptions, o.heading_offsets_radians >= 0.0, "heading_offsets_radians", ">= 0");
  RequireOption(kOptions, o.position_offsets_meters >= 0.0, "position_offsets_meters", ">= 0");
  RequireOption(kOptions, o.wide_position_offsets_meters >= 0.0, "wide_position_offsets_meters", ">= 0");
  RequireOption(kOptions, o.agreement_meters > 0.0, "agreement_meters", "> 0");
  RequireOption(kOptions, o.agreement_radians > 0.0, "agreement_radians", "> 0");
  RequireOption(kOptions, o.loop_information_scale > 0.0, "loop_information_scale", "> 0");
  RequireOption(kOptions, o.max_match_anisotropy == 0.0 || o.max_match_anisotropy >= 1.0, "max_match_anisotropy",
                "0 or >= 1");
  RequireOption(kOptions, o.max_through_wall_fraction >= 0.0 && o.max_through_wall_fraction <= 1.0,
                "max_through_wall_fraction", "in [0, 1]");
  RequireOption(kOptions, o.max_loop_chi_square > 0.0, "max_loop_chi_square", "> 0");
  RequireOption(kOptions, o.rebuild_shift_meters >= 0.0, "rebuild_shift_meters", ">= 0");
  RequireOption(kOptions, o.rebuild_shift_radians >= 0.0, "rebuild_shift_radians", ">= 0");
  matcher_ = std::make_unique<registration::IcpScanMatcher>(o.icp);
}

LoopCloser::~LoopCloser() = default;

void LoopCloser::AddKeyframe(const Frame& frame, const Pose2& pose, LoopClosureEvent* event) {
  Keyframe k;
  k.frame_index = frame.index;
  k.map_from_robot = pose;
  k.map_from_robot_at_rebuild = pose;
  k.scan = frame.scan;
  k.robot_from_laser = frame.robot_from_laser;
  k.points_robot = frame.points_robot;
  k.path_meters = path_meters_;
  keyframes_.push_back(std::move(k));
  graph_.AddVertex(static_cast<long>(frame.index), pose);  // g2o ids: the scan index
  covariance_since_keyframe_.setZero();
  event->keyframe_added = true;
}

void LoopCloser::AccumulateCovariance(const Frame& frame, const Pose2& pose) {
  // The relative uncertainty since the keyframe grows with each increment's (in the increment's
  // frame; to first order the sum of the rotated covariances).
  const Keyframe& k = keyframes_.back();
  const Pose2 keyframe_from_previous = Between(k.map_from_robot, pose) * frame.increment.mean.inverse();
  Eigen::Matrix3d d_previous, d_increment;
  ComposeJacobians(keyframe_from_previous, frame.increment.mean, &d_previous, &d_increment);
  covariance_since_keyframe_ = d_previous * covariance_since_keyframe_ * d_previous.transpose() +
                               d_increment * frame.increment.covariance * d_increment.transpose();
}

LoopClosureEvent LoopCloser::Update(const Frame& frame) { return Update(frame, frame.map_from_robot.mean); }

LoopClosureEvent LoopCloser::Update(const Frame& frame, const Pose2& pose) {
  LoopClosureEvent event;
  if (anchors_.size() != frame.index) {
    throw std::invalid_argument("LoopCloser::Update: frame " + std::to_string(frame.index) +
                                " out of order (expected " + std::to_string(anchors_.size()) + ")");
  }
  if (keyframes_.empty()) {
    AddKeyframe(frame, pose, &event);
    graph_.fixed_vertex = 0;
    anchors_.push_back({0, Pose2()});
    last_pose_ = pose;
    return event;
  }

  path_meters_ += Between(last_pose_, pose).translation().norm();
  last_pose_ = pose;
  AccumulateCovariance(frame, pose);
  const Pose2 keyframe_from_robot = Between(keyframes_.back().map_from_robot, pose);
  const bool far = keyframe_from_robot.translation().norm() >= options_.keyframe_distance_meters ||
                   std::abs(keyframe_from_robot.theta()) >= options_.keyframe_rotation_radians;
  if (!far) {
    anchors_.push_back({keyframes_.size() - 1, keyframe_from_robot});
    return event;
  }

  // A new keyframe, tied to the previous one by the sequential edge.
  const std::size_t previous = keyframes_.size() - 1;
  const Eigen::Matrix3d sequential_covariance = covariance_since_keyframe_;
  AddKeyframe(frame, pose, &event);
  const std::size_t current = keyframes_.size() - 1;
  keyframes_[current].previous_from_this = keyframe_from_robot;
  graph_.AddEdge(previous, current, keyframe_from_robot,
                 Information(ErrorCovariance(keyframe_from_robot, sequential_covariance)));
  anchors_.push_back({current, Pose2()});

  ++keyframes_since_search_;
  if (keyframes_since_search_ < options_.search_every_keyframes) return event;
  keyframes_since_search_ = 0;
  CloseLoops(current, &event);
  return event;
}

std::vector<std::size_t> LoopCloser::Candidates(std::size_t current) const {
  // Far enough behind along the path, near enough in space for the drift since.
  const Keyframe& now = keyframes_[current];
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t c = 0; c < current; ++c) {
    const Keyframe& k = keyframes_[c];
    const double separation = now.path_meters - k.path_meters;
    if (separation < options_.min_path_separation_meters) break;  // keyframes are in path order
    const double radius = std::min(options_.max_search_radius_meters,
                                   options_.search_radius_meters + 3.0 * options_.drift_per_meter * separation);
    const double distance = (k.map_from_robot.translation() - now.map_from_robot.translation()).norm();
    if (distance <= radius) near.emplace_back(distance, c);
  }
  std::sort(near.begin(), near.end());
  std::vector<std::size_t> chosen;
  for (const auto& candidate : near) {
    const std::size_t c = candidate.second;  // a named copy: C++17 lambdas cannot capture bindings
    if (chosen.size() >= options_.max_candidates) break;
    // Candidates from different visits: not within one submap of a chosen one.
    const bool overlaps = std::any_of(chosen.begin(), chosen.end(), [&](std::size_t other) {
      const std::size_t gap = other > c ? other - c : c - other;
      return gap <= 2 * options_.submap_half_keyframes;
    });
    if (!overlaps) chosen.push_back(c);
  }
  return chosen;
}

void LoopCloser::CloseLoops(std::size_t current, LoopClosureEvent* event) {
  const auto search_start = std::chrono::steady_clock::now();
  const std::vector<std::size_t> chosen = Candidates(current);
  const std::size_t first_new_edge = graph_.edges.size();
  const double chi_square_before = ChiSquare(graph_);
  const auto verification_start = std::chrono::steady_clock::now();
  candidate_search_seconds_ += std::chrono::duration<double>(verification_start - search_start).count();
  for (const std::size_t c : chosen) {
    ++event->proposed;
    ++proposed_;
    if (TryLoop(c)) ++event->accepted;
  }
  verification_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - verification_start).count();
  if (event->accepted == 0) {
    event->rejected = event->proposed;
    rejected_ += event->proposed;
    return;
  }

  const std::vector<Pose2> before = graph_.poses;  // the keyframes' poses
  if (!OptimizeAndCheck(first_new_edge, chi_square_before)) {
    event->accepted = 0;
    event->rejected = event->proposed;
    rejected_ += event->proposed;
    return;
  }
  event->keyframe_corrections.resize(keyframes_.size());
  for (std::size_t k = 0; k < keyframes_.size(); ++k)
    event->keyframe_corrections[k] = keyframes_[k].map_from_robot * before[k].inverse();
  // The loop edges of this keyframe that survived the consistency check.
  event->accepted = static_cast<std::size_t>(std::count_if(
      loop_edges_.begin(), loop_edges_.end(), [&](std::size_t e) { return graph_.edges[e].to == current; }));
  event->rejected = event->proposed - event->accepted;
  rejected_ += event->rejected;
  event->optimized = true;
  event->correction = event->keyframe_corrections[current];
  event->rebuild_maps = MovedSinceRebuild();
}

bool LoopCloser::MovedSinceRebuild() {
  bool moved = false;
  for (const Keyframe& k : keyframes_) {
    const Pose2 shift = Between(k.map_from_robot_at_rebuild, k.map_from_robot);
    if (shift.translation().norm() > options_.rebuild_shift_meters ||
        std::abs(shift.theta()) > options_.rebuild_shift_radians) {
      moved = true;
      break;
    }
  }
  if (moved)
    for (Keyframe& k : keyframes_) k.map_from_robot_at_rebuild = k.map_from_robot;
  return moved;
}

std::optional<registration::MatchResult> LoopCloser::VerifiedMatch(
    const registration::IcpScanMatcher::Cloud::ConstPtr& source, const Pose2& guess) {
  const double h = options_.heading_offsets_radians, d = options_.position_offsets_meters;
  // Starts in the current keyframe's frame: the guess, turned, and moved ahead/behind/sideways.
  const Pose2 offsets[] = {Pose2(),
                           Pose2(0.0, 0.0, -h),
                           Pose2(0.0, 0.0, h),
                           Pose2(d, 0.0, 0.0),
                           Pose2(-d, 0.0, 0.0),
                           Pose2(0.0, d, 0.0),
                           Pose2(0.0, -d, 0.0)};
  std::vector<registration::MatchResult> accepted;
  for (std::size_t i = 0; i < std::size(offsets); ++i) {
    // Most candidates do not match at all: when neither the guess nor the turned starts are
    // accepted, the shifted ones are not tried (they only test an accepted match's agreement).
    if (i == 3 && accepted.empty()) break;
    const registration::MatchResult result = matcher_->Match(source, guess * offsets[i]);
    if (result.accepted) accepted.push_back(result);
  }
  if (accepted.empty()) {
    ++rejected_no_match_;
    return std::nullopt;
  }
  const registration::MatchResult best = *std::max_element(
      accepted.begin(), accepted.end(), [](const registration::MatchResult& a, const registration::MatchResult& b) {
        return a.inlier_fraction < b.inlier_fraction;
      });
  const auto agrees = [&](const registration::MatchResult& other) {
    const Pose2 difference = Between(best.target_from_source, other.target_from_source);
    return difference.translation().norm() <= options_.agreement_meters &&
           std::abs(difference.theta()) <= options_.agreement_radians;
  };
  if (!std::all_of(accepted.begin(), accepted.end(), agrees)) {
    ++rejected_ambiguous_;
    return std::nullopt;  // ambiguous: the starts disagree
  }
  if (const double w = options_.wide_position_offsets_meters; w > 0.0) {
    for (const Pose2& offset : {Pose2(w, 0.0, 0.0), Pose2(-w, 0.0, 0.0), Pose2(0.0, w, 0.0), Pose2(0.0, -w, 0.0)}) {
      // Another place, not the same one reached less exactly: half the offset or more away.
      const registration::MatchResult result = matcher_->Match(source, guess * offset);
      if (result.accepted &&
          Between(best.target_from_source, result.target_from_source).translation().norm() >= 0.5 * w) {
        ++rejected_ambiguous_;
        return std::nullopt;  // it fits somewhere else as well
      }
    }
  }
  return best;
}

bool LoopCloser::TryLoop(std::size_t candidate) {
  const std::size_t current = keyframes_.size() - 1;
  const Keyframe& target_keyframe = keyframes_[candidate];
  const std::size_t first =
      candidate >= options_.submap_half_keyframes ? candidate - options_.submap_half_keyframes : 0;
  const std::size_t last = std::min(candidate + options_.submap_half_keyframes, current - 1);
  // The submap holds only keyframes of the candidate's visit: far behind the current one along the path.
  std::vector<std::size_t> members;
  for (std::size_t k = first; k <= last; ++k)
    if (keyframes_[current].path_meters - keyframes_[k].path_meters >= options_.min_path_separation_meters)
      members.push_back(k);
  auto target = std::make_shared<registration::IcpScanMatcher::Cloud>();
  for (const std::size_t k : members) {
    const Keyframe& member = keyframes_[k];
    registration::AppendToCloud(member.points_robot, Between(target_keyframe.map_from_robot, member.map_from_robot),
                                Stride(member.points_robot.size(), options_.max_points_per_scan), target.get());
  }
  auto source = std::make_shared<registration::IcpScanMatcher::Cloud>();
  registration::AppendToCloud(keyframes_[current].points_robot, Pose2(),
                              Stride(keyframes_[current].points_robot.size(), options_.max_points_per_scan),
                              source.get());
  if (target->empty() || source->empty()) return false;
  matcher_->setInputTarget(target);

  const Pose2 guess = Between(target_keyframe.map_from_robot, keyframes_[current].map_from_robot);
  const std::optional<registration::MatchResult> best = VerifiedMatch(source, guess);
  if (!best) return false;
  if (ThroughWalls(candidate, members, best->target_from_source)) {
    ++rejected_through_walls_;
    return false;
  }
  Eigen::Matrix3d covariance = best->covariance;
  if (const auto axis = registration::DegenerateTranslationAxis(covariance, options_.max_match_anisotropy)) {
    registration::FreeTranslationAxis(*axis, options_.max_search_radius_meters * options_.max_search_radius_meters,
                                      &covariance);
    ++degenerate_loops_;
  }
  const Eigen::Matrix3d information =
      options_.loop_information_scale * Information(ErrorCovariance(best->target_from_source, covariance));
  graph_.AddEdge(candidate, current, best->target_from_source, information);
  loop_edges_.push_back(graph_.edges.size() - 1);
  return true;
}

bool LoopCloser::ThroughWalls(std::size_t candidate, const std::vector<std::size_t>& members,
                              const Pose2& candidate_from_current) const {
  if (options_.max_through_wall_fraction <= 0.0) return false;
  const Keyframe& target_keyframe = keyframes_[candidate];
  const Keyframe& now = keyframes_.back();
  SeenWalls walls;
  for (const std::size_t k : members)
    walls.AddKeyframe(keyframes_[k].points_robot,
                      Between(target_keyframe.map_from_robot, keyframes_[k].map_from_robot));
  return walls.ThroughFraction(now.points_robot, candidate_from_current, now.robot_from_laser) >
         options_.max_through_wall_fraction;
}

bool LoopCloser::OptimizeAndCheck(std::size_t first_new_edge, double chi_square_before) {
  const auto start = std::chrono::steady_clock::now();
  struct AddTime {
    double& total;
    std::chrono::steady_clock::time_point start;
    ~AddTime() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } add_time{optimization_seconds_, start};
  const std::vector<Pose2> saved = graph_.poses;
  const std::size_t new_edges = graph_.edges.size() - first_new_edge;
  Optimize(graph_, options_.optimizer);
  ++optimizations_;
  // What the new loop edges cost the rest of the graph: the χ² they add at the optimum. A true
  // loop adds about its own innovation's χ² (3 dof); a false one bends the graph and adds much
  // more, even where the robust kernel lets the bent graph fit it.
  if (new_edges > 0 &&
      ChiSquare(graph_) - chi_square_before > options_.max_loop_chi_square * static_cast<double>(new_edges)) {
    graph_.edges.resize(first_new_edge);
    loop_edges_.erase(
        std::remove_if(loop_edges_.begin(), loop_edges_.end(), [&](std::size_t e) { return e >= first_new_edge; }),
        loop_edges_.end());
    graph_.poses = saved;
    rejected_inconsistent_ += new_edges;
    return false;
  }
  for (int round = 0; round < 3; ++round) {
    // Loop edges that disagree with the rest of the graph after the optimization go.
    std::vector<bool> drop(graph_.edges.size(), false);
    bool any = false;
    for (const std::size_t e : loop_edges_) {
      if (EdgeChiSquare(graph_, graph_.edges[e]) > options_.max_loop_chi_square) {
        drop[e] = true;
        any = true;
      }
    }
    if (!any) break;
    rejected_inconsistent_ += static_cast<std::size_t>(std::count(drop.begin(), drop.end(), true));
    decltype(graph_.edges) kept_edges;
    std::vector<std::size_t> kept_loops;
    std::vector<bool> is_loop(graph_.edges.size(), false);
    for (const std::size_t e : loop_edges_) is_loop[e] = true;
    for (std::size_t e = 0; e < graph_.edges.size(); ++e) {
      if (drop[e]) continue;
      if (is_loop[e]) kept_loops.push_back(kept_edges.size());
      kept_edges.push_back(graph_.edges[e]);
    }
    graph_.edges = std::move(kept_edges);
    loop_edges_ = std::move(kept_loops);
    Optimize(graph_, options_.optimizer);
    ++optimizations_;
  }
  for (std::size_t k = 0; k < keyframes_.size(); ++k) keyframes_[k].map_from_robot = graph_.poses[k];
  return true;
}

bool LoopCloser::AddLoopEdge(std::size_t from, std::size_t to, const Pose2& measurement,
                             const Eigen::Matrix3d& information) {
  if (from >= keyframes_.size() || to >= keyframes_.size() || from == to)
    throw std::out_of_range("LoopCloser::AddLoopEdge: no keyframe pair " + std::to_string(from) + ", " +
                            std::to_string(to));
  const std::size_t first_new_edge = graph_.edges.size();
  const double chi_square_before = ChiSquare(graph_);
  graph_.AddEdge(from, to, measurement, information);
  loop_edges_.push_back(graph_.edges.size() - 1);
  ++proposed_;
  OptimizeAndCheck(first_new_edge, chi_square_before);
  const bool kept = std::any_of(loop_edges_.begin(), loop_edges_.end(), [&](std::size_t e) {
    const PoseEdge& edge = graph_.edges[e];
    return edge.from == from && edge.to == to && edge.measurement.x() == measurement.x() &&
           edge.measurement.y() == measurement.y() && edge.measurement.theta() == measurement.theta();
  });
  if (!kept) ++rejected_;
  return kept;
}

std::vector<Pose2> LoopCloser::CorrectedPath() const {
  std::vector<Pose2> path;
  path.reserve(anchors_.size());
  for (std::size_t i = 0; i < anchors_.size(); ++i) {
    const Anchor& a = anchors_[i];
    const Keyframe& k = keyframes_[a.keyframe];
    const Pose2 from_this = k.map_from_robot * a.keyframe_from_robot;
    if (a.keyframe + 1 >= keyframes_.size() || k.frame_index == i) {
      path.push_back(from_this);
      continue;
    }
    const Keyframe& next = keyframes_[a.keyframe + 1];
    const Pose2 from_next = next.map_from_robot * Between(next.previous_from_this, a.keyframe_from_robot);
    const double f = static_cast<double>(i - k.frame_index) / static_cast<double>(next.frame_index - k.frame_index);
    const double theta = from_this.theta() + f * NormalizeAngle(from_next.theta() - from_this.theta());
    const Eigen::Vector2d t = (1.0 - f) * from_this.translation() + f * from_next.translation();
    path.emplace_back(t.x(), t.y(), NormalizeAngle(theta));
  }
  return path;
}

}  // namespace raslam::loop_closure
