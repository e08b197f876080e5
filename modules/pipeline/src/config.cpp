#include "raslam/pipeline/config.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "raslam/core/errors.hpp"

namespace raslam::pipeline {
namespace {

static_assert(std::is_same_v<std::size_t, std::uint64_t>, "seed binds as size_t");

/// An enum option, written and read as one of its names.
struct EnumField {
  std::function<std::string()> get;
  std::function<bool(const std::string&)> set;  ///< false for a name that is none of them
  std::string names;                            ///< "a, b or c", for the error
};

template <typename E>
EnumField Enum(E* field, std::vector<std::pair<E, std::string>> names) {
  EnumField bound;
  bound.get = [field, names] {
    for (const auto& [value, name] : names)
      if (*field == value) return name;
    return std::string("?");
  };
  bound.set = [field, names](const std::string& text) {
    for (const auto& [value, name] : names) {
      if (name != text) continue;
      *field = value;
      return true;
    }
    return false;
  };
  for (std::size_t i = 0; i < names.size(); ++i)
    bound.names += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i].second;
  return bound;
}

using Value = std::variant<double*, int*, std::size_t*, bool*, EnumField>;

struct Binding {
  std::string section;  ///< dotted path of the section, e.g. "scan_match.icp"
  std::string key;
  Value value;
  std::string unit;  ///< for the comment in ToYaml
};

// The bindings of the motion estimate: preprocessing, odometry, scan matching.
std::vector<Binding> BindMotion(RunOptions& o) {
  auto& p = o.preprocess;
  auto& n = o.odometry_noise;
  auto& og = o.odometry_gate;
  auto& s = o.scan_match;
  auto& i = o.scan_match.icp;
  return {
      {"preprocess", "min_range_meters", &p.min_range_meters, "m"},
      {"preprocess", "max_range_meters", &p.max_range_meters, "m"},
      {"odometry_noise", "translation_stddev_per_meter", &n.translation_stddev_per_meter, "m/m"},
      {"odometry_noise", "translation_stddev_per_radian_meters", &n.translation_stddev_per_radian_meters, "m/rad"},
      {"odometry_noise", "rotation_stddev_per_meter_radians", &n.rotation_stddev_per_meter_radians, "rad/m"},
      {"odometry_noise", "rotation_stddev_per_radian", &n.rotation_stddev_per_radian, "rad/rad"},
      {"odometry_noise", "min_translation_stddev_meters", &n.min_translation_stddev_meters, "m"},
      {"odometry_noise", "min_rotation_stddev_radians", &n.min_rotation_stddev_radians, "rad"},
      {"odometry_gate", "max_speed_meters_per_second", &og.max_speed_meters_per_second, "m/s"},
      {"odometry_gate", "max_turn_rate_radians_per_second", &og.max_turn_rate_radians_per_second, "rad/s"},
      {"odometry_gate", "min_interval_seconds", &og.min_interval_seconds, "s"},
      {"scan_match", "fuse_odometry", &s.fuse_odometry, "bool"},
      {"scan_match", "fuse_prediction", &s.fuse_prediction, "bool"},
      {"scan_match", "prediction_translation_stddev_meters_per_second",
       &s.prediction_translation_stddev_meters_per_second, "m/s"},
      {"scan_match", "prediction_rotation_stddev_radians_per_second", &s.prediction_rotation_stddev_radians_per_second,
       "rad/s"},
      {"scan_match", "velocity_window_frames", &s.velocity_window_frames, "count"},
      {"scan_match", "gap_seconds", &s.gap_seconds, "s"},
      {"scan_match", "degenerate_stddev_meters", &s.degenerate_stddev_meters, "m"},
      {"scan_match", "degenerate_anisotropy", &s.degenerate_anisotropy, "ratio of stddevs, 0 = off"},
      {"scan_match", "odometry_disagreement_chi2", &s.odometry_disagreement_chi2,
       "squared Mahalanobis distance, 0 = off"},
      {"scan_match", "prediction_disagreement_chi2", &s.prediction_disagreement_chi2,
       "squared Mahalanobis distance, 0 = off"},
      {"scan_match", "max_discriminating_fraction", &s.max_discriminating_fraction, "fraction"},
      {"scan_match", "disagreement_margin_meters", &s.disagreement_margin_meters, "m"},
      {"scan_match", "moving_object_memory_seconds", &s.moving_object_memory_seconds, "s"},
      {"scan_match", "moving_object_max_extent_meters", &s.moving_object_max_extent_meters, "m"},
      {"scan_match", "hold_degenerate_axis", &s.hold_degenerate_axis, "bool"},
      {"scan_match", "gap_search_step_radians", &s.gap_search_step_radians, "rad, 0 = off"},
      {"scan_match.odometry_calibration", "enabled", &s.odometry_calibration.enabled, "bool"},
      {"scan_match.odometry_calibration", "memory_meters", &s.odometry_calibration.memory_meters, "m"},
      {"scan_match.odometry_calibration", "memory_radians", &s.odometry_calibration.memory_radians, "rad"},
      {"scan_match.odometry_calibration", "prior_meters", &s.odometry_calibration.prior_meters, "m"},
      {"scan_match.odometry_calibration", "prior_radians", &s.odometry_calibration.prior_radians, "rad"},
      {"scan_match.odometry_calibration", "max_scale_error", &s.odometry_calibration.max_scale_error, "fraction"},
      {"scan_match.odometry_calibration", "max_drift_radians_per_meter",
       &s.odometry_calibration.max_drift_radians_per_meter, "rad/m"},
      {"scan_match.odometry_calibration", "max_disagreement", &s.odometry_calibration.max_disagreement, "fraction"},
      {"scan_match", "gap_search_min_gain", &s.gap_search_min_gain, "fraction"},
      {"scan_match.icp", "max_correspondence_distance_meters", &i.max_correspondence_distance_meters, "m"},
      {"scan_match.icp", "coarse_correspondence_distance_meters", &i.coarse_correspondence_distance_meters,
       "m, 0 = off"},
      {"scan_match.icp", "max_iterations", &i.max_iterations, "count"},
      {"scan_match.icp", "weak_axis_keeps_guess_anisotropy", &i.weak_axis_keeps_guess_anisotropy,
       "ratio of stddevs, 0 = off"},
      {"scan_match.icp", "transformation_epsilon", &i.transformation_epsilon, "squared transform change"},
      {"scan_match.icp", "min_points", &i.min_points, "count"},
      {"scan_match.icp", "inlier_distance_meters", &i.inlier_distance_meters, "m"},
      {"scan_match.icp", "min_inlier_fraction", &i.min_inlier_fraction, "fraction"},
      {"scan_match.icp", "max_fitness_square_meters", &i.max_fitness_square_meters, "m^2"},
      {"scan_match.icp", "point_to_line_iterations", &i.point_to_line_iterations, "count, 0 = off"},
      {"scan_match.icp", "point_to_line_huber_meters", &i.point_to_line_huber_meters, "m"},
      {"scan_match.icp", "normal_radius_meters", &i.normal_radius_meters, "m"},
      {"scan_match.icp", "normal_max_neighbors", &i.normal_max_neighbors, "count"},
      {"scan_match.icp", "covariance_scale", &i.covariance_scale, "factor"},
      {"scan_match.icp", "min_translation_stddev_meters", &i.min_translation_stddev_meters, "m"},
      {"scan_match.icp", "min_rotation_stddev_radians", &i.min_rotation_stddev_radians, "rad"},
  };
}

// The bindings of the maps: features, landmarks, moving objects, submap, grid.
std::vector<Binding> BindMaps(RunOptions& o) {
  auto& m = o.submap;
  auto& d = o.moving_objects;
  auto& f = o.features;
  auto& fm = o.feature_map;
  auto& g = o.grid;
  auto& r = o.grid_refine;
  return {
      {"features", "enabled", &f.enabled, "bool"},
      {"features.extractor", "max_jump_meters", &f.extractor.max_jump_meters, "m"},
      {"features.extractor", "max_jump_range_fraction", &f.extractor.max_jump_range_fraction, "fraction of the range"},
      {"features.extractor", "max_bearing_gap_radians", &f.extractor.max_bearing_gap_radians, "rad"},
      {"features.extractor", "min_range_meters", &f.extractor.min_range_meters, "m"},
      {"features.extractor", "max_range_meters", &f.extractor.max_range_meters, "m"},
      {"features.extractor", "min_points", &f.extractor.min_points, "count"},
      {"features.extractor", "max_points", &f.extractor.max_points, "count"},
      {"features.extractor", "min_width_meters", &f.extractor.min_width_meters, "m"},
      {"features.extractor", "max_width_meters", &f.extractor.max_width_meters, "m"},
      {"features.extractor", "min_radius_meters", &f.extractor.min_radius_meters, "m"},
      {"features.extractor", "max_radius_meters", &f.extractor.max_radius_meters, "m"},
      {"features.extractor", "max_point_residual_meters", &f.extractor.max_point_residual_meters, "m"},
      {"features.extractor", "min_inlier_fraction", &f.extractor.min_inlier_fraction, "fraction"},
      {"features.extractor", "ransac_max_iterations", &f.extractor.ransac_max_iterations, "count"},
      {"features.extractor", "max_rms_residual_meters", &f.extractor.max_rms_residual_meters, "m"},
      {"features.extractor", "min_line_rms_ratio", &f.extractor.min_line_rms_ratio, "ratio"},
      {"features.extractor", "min_arc_coverage", &f.extractor.min_arc_coverage, "fraction"},
      {"features.extractor", "max_arc_coverage", &f.extractor.max_arc_coverage, "fraction"},
      {"features.extractor", "range_stddev_meters", &f.extractor.range_stddev_meters, "m"},
      {"features.extractor", "bearing_stddev_radians", &f.extractor.bearing_stddev_radians, "rad"},
      {"feature_map", "gate_chi_square", &fm.gate_chi_square, "chi-square, 2 dof"},
      {"feature_map", "search_radius_meters", &fm.search_radius_meters, "m"},
      {"feature_map", "confirm_observations", &fm.confirm_observations, "count"},
      {"feature_map", "max_excess_misses", &fm.max_excess_misses, "count"},
      {"feature_map", "view_range_meters", &fm.view_range_meters, "m"},
      {"feature_map", "min_pose_stddev_meters", &fm.min_pose_stddev_meters, "m"},
      {"feature_map", "min_landmark_stddev_meters", &fm.min_landmark_stddev_meters, "m"},
      {"feature_map", "min_pose_stddev_radians", &fm.min_pose_stddev_radians, "rad"},
      {"feature_map", "min_miss_angular_width_radians", &fm.min_miss_angular_width_radians, "rad"},
      {"feature_map", "fusion_every_updates", &fm.fusion_every_updates, "count, 0 = never"},
      {"feature_map", "max_pair_distance_meters", &fm.max_pair_distance_meters, "m"},
      {"moving_objects", "enabled", &d.enabled, "bool"},
      {"moving_objects", "max_free_probability", &d.max_free_probability, "probability"},
      {"moving_objects", "margin_cells", &d.margin_cells, "cells"},
      {"moving_objects", "min_scans_in_map", &d.min_scans_in_map, "count"},
      {"submap", "max_scans", &m.max_scans, "count"},
      {"submap", "min_translation_meters", &m.min_translation_meters, "m"},
      {"submap", "min_rotation_radians", &m.min_rotation_radians, "rad"},
      {"grid", "resolution_meters", &g.resolution_meters, "m"},
      {"grid", "hit_probability", &g.hit_probability, "probability"},
      {"grid", "miss_probability", &g.miss_probability, "probability"},
      {"grid", "clamp_min_probability", &g.clamp_min_probability, "probability"},
      {"grid", "clamp_max_probability", &g.clamp_max_probability, "probability"},
      {"grid", "occupied_probability", &g.occupied_probability, "probability"},
      {"grid", "free_probability", &g.free_probability, "probability"},
      {"grid", "max_range_meters", &g.max_range_meters, "m"},
      {"grid", "no_return_free_range_meters", &g.no_return_free_range_meters, "m"},
      {"grid", "likelihood_max_distance_meters", &g.likelihood_max_distance_meters, "m"},
      {"grid_refine", "max_iterations", &r.max_iterations, "count"},
      {"grid_refine", "sigma_meters", &r.sigma_meters, "m"},
      {"grid_refine", "huber_meters", &r.huber_meters, "m"},
      {"grid_refine", "min_points", &r.min_points, "count"},
      {"grid_refine", "max_correction_meters", &r.max_correction_meters, "m"},
      {"grid_refine", "max_correction_radians", &r.max_correction_radians, "rad"},
  };
}

// The bindings of the particle filter.
std::vector<Binding> BindLocalization(RunOptions& o) {
  auto& l = o.localization;
  return {
      {"localization", "refine_mean", &l.refine_mean, "bool"},
      {"localization.filter", "sample_count", &l.filter.sample_count, "count"},
      {"localization.filter", "seed", &l.filter.seed, "integer"},
      {"localization.filter", "proposal_scale", &l.filter.proposal_scale, "factor"},
      {"localization.filter", "antithetic", &l.filter.antithetic, "bool"},
      {"localization.filter", "min_effective_sample_fraction", &l.filter.min_effective_sample_fraction, "fraction"},
      {"localization.grid_term", "sigma_meters", &l.grid_term.sigma_meters, "m"},
      {"localization.grid_term", "huber_meters", &l.grid_term.huber_meters, "m"},
      {"localization.grid_term", "point_stride", &l.grid_term.point_stride, "count"},
      {"localization.proposal", "max_iterations", &l.proposal.max_iterations, "count"},
      {"localization.proposal", "min_points", &l.proposal.min_points, "count"},
      {"localization.proposal", "max_correction_meters", &l.proposal.max_correction_meters, "m"},
      {"localization.proposal", "max_correction_radians", &l.proposal.max_correction_radians, "rad"},
      {"localization.refine", "max_iterations", &l.refine.max_iterations, "count"},
      {"localization.refine", "sigma_meters", &l.refine.sigma_meters, "m"},
      {"localization.refine", "huber_meters", &l.refine.huber_meters, "m"},
      {"localization.refine", "min_points", &l.refine.min_points, "count"},
      {"localization.refine", "max_correction_meters", &l.refine.max_correction_meters, "m"},
      {"localization.refine", "max_correction_radians", &l.refine.max_correction_radians, "rad"},
  };
}

// The bindings of loop closure.
std::vector<Binding> BindLoopClosure(RunOptions& o) {
  auto& c = o.loop_closure;
  return {
      {"loop_closure", "keyframe_distance_meters", &c.keyframe_distance_meters, "m"},
      {"loop_closure", "keyframe_rotation_radians", &c.keyframe_rotation_radians, "rad"},
      {"loop_closure", "search_radius_meters", &c.search_radius_meters, "m"},
      {"loop_closure", "drift_per_meter", &c.drift_per_meter, "m/m"},
      {"loop_closure", "max_search_radius_meters", &c.max_search_radius_meters, "m"},
      {"loop_closure", "min_path_separation_meters", &c.min_path_separation_meters, "m"},
      {"loop_closure", "submap_half_keyframes", &c.submap_half_keyframes, "count"},
      {"loop_closure", "max_candidates", &c.max_candidates, "count"},
      {"loop_closure", "max_points_per_scan", &c.max_points_per_scan, "count"},
      {"loop_closure", "search_every_keyframes", &c.search_every_keyframes, "count"},
      {"loop_closure", "heading_offsets_radians", &c.heading_offsets_radians, "rad"},
      {"loop_closure", "position_offsets_meters", &c.position_offsets_meters, "m"},
      {"loop_closure", "wide_position_offsets_meters", &c.wide_position_offsets_meters, "m, 0 = off"},
      {"loop_closure", "agreement_meters", &c.agreement_meters, "m"},
      {"loop_closure", "agreement_radians", &c.agreement_radians, "rad"},
      {"loop_closure", "loop_information_scale", &c.loop_information_scale, "factor"},
      {"loop_closure", "max_match_anisotropy", &c.max_match_anisotropy, "ratio of stddevs, 0 = off"},
      {"loop_closure", "max_through_wall_fraction", &c.max_through_wall_fraction, "fraction of beams, 0 = off"},
      {"loop_closure", "max_loop_chi_square", &c.max_loop_chi_square, "chi-square, 3 dof"},
      {"loop_closure", "rebuild_shift_meters", &c.rebuild_shift_meters, "m"},
      {"loop_closure", "rebuild_shift_radians", &c.rebuild_shift_radians, "rad"},
      {"loop_closure", "rebuild_scans_per_frame", &c.rebuild_scans_per_frame, "count, 0 = at once"},
      {"loop_closure", "rebuild_on_worker_thread", &c.rebuild_on_worker_thread, "bool"},
      {"loop_closure.icp", "coarse_correspondence_distance_meters", &c.icp.coarse_correspondence_distance_meters,
       "m, 0 = off"},
      {"loop_closure.icp", "max_correspondence_distance_meters", &c.icp.max_correspondence_distance_meters, "m"},
      {"loop_closure.icp", "inlier_distance_meters", &c.icp.inlier_distance_meters, "m"},
      {"loop_closure.icp", "min_inlier_fraction", &c.icp.min_inlier_fraction, "fraction"},
      {"loop_closure.icp", "max_fitness_square_meters", &c.icp.max_fitness_square_meters, "m^2"},
      {"loop_closure.icp", "max_iterations", &c.icp.max_iterations, "count"},
      {"loop_closure.icp", "transformation_epsilon", &c.icp.transformation_epsilon, "squared transform change"},
      {"loop_closure.icp", "min_points", &c.icp.min_points, "count"},
      {"loop_closure.icp", "point_to_line_iterations", &c.icp.point_to_line_iterations, "count, 0 = off"},
      {"loop_closure.icp", "point_to_line_huber_meters", &c.icp.point_to_line_huber_meters, "m"},
      {"loop_closure.icp", "weak_axis_keeps_guess_anisotropy", &c.icp.weak_axis_keeps_guess_anisotropy,
       "ratio of stddevs, 0 = off"},
      {"loop_closure.icp", "normal_radius_meters", &c.icp.normal_radius_meters, "m"},
      {"loop_closure.icp", "normal_max_neighbors", &c.icp.normal_max_neighbors, "count"},
      {"loop_closure.icp", "covariance_scale", &c.icp.covariance_scale, "factor"},
      {"loop_closure.icp", "min_translation_stddev_meters", &c.icp.min_translation_stddev_meters, "m"},
      {"loop_closure.icp", "min_rotation_stddev_radians", &c.icp.min_rotation_stddev_radians, "rad"},
      {"loop_closure.optimizer", "algorithm",
       Enum(&c.optimizer.algorithm, {{loop_closure::Algorithm::kLevenbergMarquardt, "levenberg-marquardt"},
                                     {loop_closure::Algorithm::kGaussNewton, "gauss-newton"}}),
       "name"},
      {"loop_closure.optimizer", "kernel",
       Enum(&c.optimizer.kernel, {{loop_closure::RobustKernel::kNone, "none"},
                                  {loop_closure::RobustKernel::kHuber, "huber"},
                                  {loop_closure::RobustKernel::kCauchy, "cauchy"}}),
       "name"},
      {"loop_closure.optimizer", "kernel_width", &c.optimizer.kernel_width, "Mahalanobis distance"},
      {"loop_closure.optimizer", "max_iterations", &c.optimizer.max_iterations, "count"},
      {"loop_closure.optimizer", "relative_chi_square_tolerance", &c.optimizer.relative_chi_square_tolerance,
       "fraction"},
      {"loop_closure.optimizer", "initial_lambda", &c.optimizer.initial_lambda, "relative damping"},
  };
}

// The bindings of mode localize and relocalization on a saved map.
std::vector<Binding> BindRelocalization(RunOptions& o) {
  auto& rl = o.relocalization;
  auto& gl = o.relocalization.global;
  return {
      {"localize", "match_scans_with_odometry", &o.localize.match_scans_with_odometry, "bool"},
      {"relocalization", "lost_agreement", &rl.lost_agreement, "fraction"},
      {"relocalization", "lost_after_seconds", &rl.lost_after_seconds, "s"},
      {"relocalization", "start_stddev_meters", &rl.start_stddev_meters, "m"},
      {"relocalization", "start_stddev_radians", &rl.start_stddev_radians, "rad"},
      {"relocalization.global", "position_step_meters", &gl.position_step_meters, "m"},
      {"relocalization.global", "heading_step_radians", &gl.heading_step_radians, "rad"},
      {"relocalization.global", "min_obstacle_distance_meters", &gl.min_obstacle_distance_meters, "m"},
      {"relocalization.global", "search_points", &gl.search_points, "count"},
      {"relocalization.global", "search_sigma_meters", &gl.search_sigma_meters, "m"},
      {"relocalization.global", "hypotheses", &gl.hypotheses, "count"},
      {"relocalization.global", "distinct_meters", &gl.distinct_meters, "m"},
      {"relocalization.global", "distinct_radians", &gl.distinct_radians, "rad"},
      {"relocalization.global", "inlier_distance_meters", &gl.inlier_distance_meters, "m"},
      {"relocalization.global", "evidence_per_frame", &gl.evidence_per_frame, "log-odds per frame"},
      {"relocalization.global", "min_frames", &gl.min_frames, "count"},
      {"relocalization.global", "min_probability", &gl.min_probability, "probability"},
      {"relocalization.global", "min_agreement", &gl.min_agreement, "fraction"},
      {"relocalization.global", "drop_probability", &gl.drop_probability, "probability"},
      {"relocalization.global", "research_interval_seconds", &gl.research_interval_seconds, "s"},
      {"relocalization.global.refine", "max_iterations", &gl.refine.max_iterations, "count"},
      {"relocalization.global.refine", "sigma_meters", &gl.refine.sigma_meters, "m"},
      {"relocalization.global.refine", "huber_meters", &gl.refine.huber_meters, "m"},
      {"relocalization.global.refine", "min_points", &gl.refine.min_points, "count"},
      {"relocalization.global.refine", "max_correction_meters", &gl.refine.max_correction_meters, "m"},
      {"relocalization.global.refine", "max_correction_radians", &gl.refine.max_correction_radians, "rad"},
  };
}
// The one list of configurable fields, in the order ToYaml writes them. Names equal the option
// struct fields.
std::vector<Binding> Bind(RunOptions& o) {
  std::vector<Binding> all;
  for (auto* part : {BindMotion, BindMaps, BindLocalization, BindLoopClosure, BindRelocalization}) {
    std::vector<Binding> bindings = part(o);
    all.insert(all.end(), std::make_move_iterator(bindings.begin()), std::make_move_iterator(bindings.end()));
  }
  return all;
}

std::vector<std::string> Split(const std::string& dotted) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t dot = dotted.find('.'); dot != std::string::npos; dot = dotted.find('.', start)) {
    parts.push_back(dotted.substr(start, dot - start));
    start = dot + 1;
  }
  parts.push_back(dotted.substr(start));
  return parts;
}

std::size_t LineOf(const YAML::Node& node) { return static_cast<std::size_t>(node.Mark().line + 1); }

void Assign(const std::string& path, const std::string& name, const YAML::Node& node, Value value) {
  if (const auto* e = std::get_if<EnumField>(&value)) {
    if (!node.IsScalar() || !e->set(node.Scalar()))
      throw InputError(path, LineOf(node), "'" + name + "': value '" + node.Scalar() + "' is none of " + e->names);
    return;
  }
  try {
    std::visit(
        [&](auto field) {
          if constexpr (std::is_same_v<decltype(field), EnumField>) {
            return;  // handled above
          } else {
            using T = std::remove_pointer_t<decltype(field)>;
            if constexpr (std::is_same_v<T, std::size_t>) {
              const long long v = node.as<long long>();
              if (v < 0) throw InputError(path, LineOf(node), name + " must not be negative");
              *field = static_cast<std::size_t>(v);
            } else {
              *field = node.as<T>();
            }
          }
        },
        value);
  } catch (const YAML::Exception&) {
    throw InputError(path, LineOf(node), "'" + name + "': value '" + node.Scalar() + "' has the wrong type");
  }
}

void Walk(const std::string& path, const YAML::Node& node, const std::string& section,
          const std::map<std::string, Value>& fields, const std::map<std::string, bool>& sections) {
  if (!node.IsMap())
    throw InputError(path, LineOf(node),
                     "'" + (section.empty() ? "top level" : section) + "' must be a mapping of option names");
  for (const auto& entry : node) {
    if (!entry.first.IsScalar())
      throw InputError(path, LineOf(entry.first),
                       "'" + (section.empty() ? "top level" : section) + "' has a key that is not an option name");
    const std::string key = entry.first.Scalar();
    const std::string name = section.empty() ? key : section + "." + key;
    if (const auto field = fields.find(name); field != fields.end()) {
      Assign(path, name, entry.second, field->second);
    } else if (sections.count(name) != 0) {
      Walk(path, entry.second, name, fields, sections);
    } else {
      throw InputError(path, LineOf(entry.first), "unknown option '" + name + "'");
    }
  }
}

}  // namespace

RunOptions LoadRunOptions(const std::string& path, const RunOptions& defaults) {
  RunOptions options = defaults;
  std::map<std::string, Value> fields;
  std::map<std::string, bool> sections;
  for (const Binding& b : Bind(options)) {
    fields.emplace(b.section + "." + b.key, b.value);
    for (std::size_t dot = b.section.find('.'); dot != std::string::npos; dot = b.section.find('.', dot + 1))
      sections[b.section.substr(0, dot)] = true;
    sections[b.section] = true;
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "cannot read the configuration file");
  } catch (const YAML::ParserException& e) {
    throw InputError(path, static_cast<std::size_t>(e.mark.line + 1), e.msg);
  }
  if (root.IsNull()) return options;  // an empty file changes nothing
  Walk(path, root, "", fields, sections);
  return options;
}

namespace {

/// The YAML text of one value.
std::string ValueText(const Value& value) {
  std::ostringstream out;
  if (const auto* e = std::get_if<EnumField>(&value)) return e->get();
  std::visit(
      [&](auto field) {
        if constexpr (std::is_same_v<decltype(field), EnumField>) {
          return;  // handled above
        } else {
          using T = std::remove_pointer_t<decltype(field)>;
          if constexpr (std::is_same_v<T, bool>) {
            out << (*field ? "true" : "false");
          } else if constexpr (std::is_same_v<T, double>) {
            // YAML's names for the values to_chars writes as "inf" and "nan", which read back as
            // strings.
            if (std::isnan(*field)) {
              out << ".nan";
              return;
            }
            if (std::isinf(*field)) {
              out << (*field > 0 ? ".inf" : "-.inf");
              return;
            }
            // The shortest text that reads back to the same double (0.1, not 0.10000000000000001).
            char buffer[32];
            const auto end = std::to_chars(buffer, buffer + sizeof buffer, *field).ptr;
            out << std::string_view(buffer, static_cast<std::size_t>(end - buffer));
          } else {
            out << *field;
          }
        }
      },
      value);
  return out.str();
}

}  // namespace

std::string ToYaml(const RunOptions& options) {
  RunOptions copy = options;
  RunOptions defaults;
  const std::vector<Binding> default_bindings = Bind(defaults);
  std::ostringstream out;
  std::vector<std::string> open_parts;
  std::size_t index = 0;
  for (const Binding& b : Bind(copy)) {
    const std::string default_text = ValueText(default_bindings[index++].value);
    const std::vector<std::string> parts = Split(b.section);
    std::size_t common = 0;
    while (common < parts.size() && common < open_parts.size() && parts[common] == open_parts[common]) ++common;
    for (std::size_t k = common; k < parts.size(); ++k) out << std::string(2 * k, ' ') << parts[k] << ":\n";
    open_parts = parts;
    const std::string text = ValueText(b.value);
    out << std::string(2 * parts.size(), ' ') << b.key << ": " << text << "  # " << b.unit;
    if (text != default_text) out << "; default " << default_text;
    out << "\n";
  }
  return out.str();
}

}  // namespace raslam::pipeline
