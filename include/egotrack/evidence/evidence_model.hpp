#pragma once
/// @file evidence/evidence_model.hpp
/// The run-time choice of measurement model: every source of MotionEvidence for the particle
/// filter (the compensated frame difference of compensation.hpp, and the models later issues
/// add) implements EvidenceModel, and `evidence.kind` picks one.

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>
#include <utility>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"

namespace egotrack {

/// Which measurement model turns a frame pair and its ego-motion into MotionEvidence.
enum class EvidenceKind : std::uint8_t {
  Difference,  ///< |cur - warp(prev)|, Jung & Sukhatme's Eq. 6 (compensation.hpp).
  Flow,        ///< Dense residual flow after ego-compensation (flow_evidence.hpp).
  Epipolar,    ///< Dense flow against the epipolar geometry (epipolar_evidence.hpp).
  /// Per segment of the sequence: epipolar where the scene shows depth (the background's
  /// residual after the best homography, EpipolarGeometry::homography_residual, above
  /// evidence.auto_residual), else difference. Needs an estimator that reports the geometry
  /// (ego.kind epipolar); without it, always difference.
  Auto,
  /// The current frame against a compensated per-cell background model, after fastMCD
  /// (background_evidence.hpp).
  Background,
};
template <>
struct EnumNames<EvidenceKind> {
  static constexpr std::string_view what = "evidence";
  static constexpr std::array<std::pair<EvidenceKind, std::string_view>, 5> names{
      {{EvidenceKind::Difference, "difference"},
       {EvidenceKind::Flow, "flow"},
       {EvidenceKind::Epipolar, "epipolar"},
       {EvidenceKind::Auto, "auto"},
       {EvidenceKind::Background, "background"}}};
};

/// Which measurement model the pipeline runs (each model's own settings are its section).
struct EvidenceConfig {
  static constexpr std::string_view key_path = "evidence";
  EvidenceKind kind = EvidenceKind::Difference;
  FlowEvidenceConfig flow;  ///< The residual-flow model's settings.
  EpipolarEvidenceConfig epipolar;  ///< Settings of kind = epipolar.
  BackgroundEvidenceConfig background;  ///< Settings of kind = background.
  /// kind = auto: the scene has depth when the smoothed homography residual of the
  /// background exceeds this (back to difference below 0.7 of it), pixels (docs/parallax.md).
  double auto_residual = 0.35;
};

template <class Keys>
void describe(Keys& k, EvidenceConfig& c) {
  k(c.kind, "kind",
    "Measurement model of the particle filter: the ego-compensated frame difference (compensation.*), the dense "
    "residual flow (evidence.flow.*), dense flow against the epipolar geometry (evidence.epipolar.*; needs ego.kind "
    "epipolar), auto: per segment, epipolar where the scene shows depth, or the compensated background model "
    "(evidence.background.*).");
  k.section(c.flow, "flow", "Dense residual flow after ego-compensation, against its own noise, where it is reliable.");
  k.section(c.epipolar, "epipolar", "The epipolar residual-flow evidence (docs/parallax.md).");
  k.section(c.background, "background", "The compensated per-cell background model (after fastMCD, docs/evidence.md).");
  k(c.auto_residual, "auto_residual",
    "kind auto: epipolar evidence while the background's smoothed residual after the best homography exceeds this "
    "(difference again below 0.7 of it), pixels.",
    in(0.05, 20));
}

/// Throws ConfigError naming the first bad key.
void validate(const EvidenceConfig& c);

/// How much each pixel of the current frame looks like it moves on its own.
///
/// Precondition: prev and cur have grey images of one size, which stays the size of the
/// first call. Models may keep state between calls (a background model); reset() forgets it.
class EvidenceModel {
 public:
  virtual ~EvidenceModel() = default;
  /// The evidence of `cur` given the previous processed frame and `ego` (maps prev to cur).
  /// When `ego.ok` is false the evidence is marked untrusted. The reference stays valid until
  /// the next call. Never throws for expected failures.
  virtual const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) = 0;
  /// Forgets what earlier frames left behind; the next call starts afresh.
  virtual void reset() {}
  /// The configuration name ("difference", ...).
  [[nodiscard]] virtual std::string_view name() const = 0;
};

/// Builds the model `evidence.kind` names, with its settings. Throws ConfigError for a bad
/// config.
[[nodiscard]] std::unique_ptr<EvidenceModel> make_evidence_model(const EvidenceConfig& evidence,
                                                                 const CompensationConfig& compensation);

}  // namespace egotrack
