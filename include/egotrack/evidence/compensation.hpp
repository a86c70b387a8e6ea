#pragma once
/// @file compensation.hpp
/// The ego-motion-compensated difference (Jung & Sukhatme's, ego-motion report Eq. 6): warp prev
/// onto cur, keep the valid region R, I_d = |cur - warp(prev)| in [0, 1] inside R and 0 outside,
/// with its integral image.

#include <memory>
#include <string_view>

#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Builds MotionEvidence frame after frame, reusing every buffer (no per-frame allocation once
/// the frame size is fixed): the "difference" evidence model.
///
/// Precondition: prev and cur have grey images of the same size.
class Compensator final : public EvidenceModel {
 public:
  /// Throws ConfigError for a bad config.
  explicit Compensator(const CompensationConfig& config = {});
  ~Compensator();
  Compensator(Compensator&&) noexcept;
  Compensator& operator=(Compensator&&) noexcept;
  Compensator(const Compensator&) = delete;
  Compensator& operator=(const Compensator&) = delete;

  /// The evidence of `cur` given `prev` and the ego-motion `ego` (maps prev to cur). When
  /// `ego.ok` is false the difference is taken without compensation and marked untrusted.
  /// The reference stays valid until the next call.
  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override;
  [[nodiscard]] std::string_view name() const override { return "difference"; }

  [[nodiscard]] const CompensationConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot helper for casual use: a fresh Compensator per call (allocates).
[[nodiscard]] MotionEvidence compensate(const Frame& prev, const Frame& cur, const EgoMotion& ego,
                                        const CompensationConfig& config = {});

}  // namespace egotrack
