#pragma once
/// @file evaluation/config.hpp
/// Settings of the scoring against ground truth (docs/evaluation.md has every definition),
/// with the description of their keys (core/config_keys.hpp).

#include <string_view>
#include <vector>

#include "egotrack/core/config_keys.hpp"

namespace egotrack {

/// Scoring against ground truth.
struct EvaluationConfig {
  static constexpr std::string_view key_path = "eval";
  double iou = 0.5;  ///< Match when IoU >= iou (precision/recall, CLEAR MOT, IDF1).
  double omega_b = 0.5;  ///< Seed 000 TP: overlap > omega_b of the detections' area...
  double omega_g = 0.5;  ///< ... and > omega_g of the GT box area.
  /// Other classes, and rows with confidence 0, are ignore regions.
  std::vector<int> classes{1};
};

template <class Keys>
void describe(Keys& k, EvaluationConfig& c) {
  k(c.iou, "iou", "Match when IoU >= iou (precision/recall, CLEAR MOT, IDF1).", in_open_closed(0, 1));
  k(c.omega_b, "omega_b", "Thoduka et al.'s true positive: overlap > omega_b of the detection's area...",
    in_closed_open(0, 1));
  k(c.omega_g, "omega_g", "... and > omega_g of the ground-truth box's area.", in_closed_open(0, 1));
  k(c.classes, "classes",
    "Ground-truth classes scored (MOTChallenge column 8; 1 = pedestrian); others are ignore regions.");
  k.rule(!c.classes.empty(), "classes", "name at least one class");
}

/// Throws ConfigError naming the first bad key.
void validate(const EvaluationConfig& c);

}  // namespace egotrack
