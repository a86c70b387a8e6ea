#pragma once
/// @file evidence/ghost_suppression.hpp
/// Difference evidence at a stride without the ghost of where an object was.

#include <memory>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"

namespace egotrack {

/// At a stride (frame numbers that step by more than 1) an object moves farther than its own
/// size between two processed frames, and the compensated difference shows it twice: where it
/// is and where it was. The place where it was differs between prev and cur, but not between
/// the frame before prev (prev2) and cur. So the evidence kept is the minimum of the two
/// differences (prev -> cur, and prev2 -> cur through the composed warps), and the plain one
/// where prev2 did not see the place (docs/tracking.md, "Big steps").
///
/// One per stream: it keeps a copy of prev's grey image as the next call's prev2 (only at a
/// stride), its own difference model and the combined evidence, all reused between calls.
class GhostSuppression {
 public:
  /// The older difference is made with the same settings as the evidence it corrects.
  GhostSuppression(const EvidenceConfig& evidence, const CompensationConfig& compensation);
  ~GhostSuppression();
  GhostSuppression(GhostSuppression&&) noexcept;
  GhostSuppression& operator=(GhostSuppression&&) noexcept;

  /// `evidence` is the difference of prev -> cur under `ego_cur_prev`. Returns it combined with
  /// the difference against the frame before prev when that is usable (a stride, both this
  /// and the previous call's ego-motion ok), else `evidence` itself; then remembers prev and
  /// ego_cur_prev for the next call. The result is valid until the next call (and shares
  /// `evidence`'s valid, raw_diff and warped_prev images).
  const MotionEvidence& apply(const MotionEvidence& evidence, const Frame& prev, const Frame& cur,
                              const EgoMotion& ego_cur_prev);

  /// Forgets the older frame (the next call is a sequence's first pair).
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
