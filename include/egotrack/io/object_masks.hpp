#pragma once
/// @file object_masks.hpp
/// Folders of per-frame object masks, as the datasets ship them, for particle precision:
///
/// | naming | example | frame | object pixels |
/// |---|---|---|---|
/// | DAVIS `Annotations/` | `00000.png` (digits only, 0-based) | number + 1 | not 0 (any colour) |
/// | FBMS-59 `GroundTruth/` | `bear02_0001_gt.pgm` (`_gt` suffix) | the number | below 255 (255 is background), and what such pixels enclose (FBMS draws some objects as outlines) |
/// | egotrack synth (3-D scene) | `masks/frame_000001.png` | the number | not 0 |
///
/// Frames are numbered as the frame sources number them (from 1, file order), so that a
/// mask's frame is the `frame` column of the tracker's outputs.

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack {

/// How a mask file marks its object pixels.
enum class MaskConvention : std::uint8_t {
  NonZero,      ///< DAVIS and synth: 0 is background.
  BelowWhite,   ///< FBMS: 255 is background, every other value an object, with what it encloses.
};

/// One mask file and the frame it is for.
struct ObjectMaskFile {
  int frame = 0;
  std::filesystem::path path;
  MaskConvention convention = MaskConvention::NonZero;
};

/// The masks of `folder` (a DAVIS `Annotations/<seq>`, an FBMS `GroundTruth`, a synth `masks`
/// folder, or a folder holding one of those as `Annotations`, `GroundTruth` or `masks`),
/// sorted by frame. Files whose names carry no frame number are left out. Throws InputError
/// naming the folder when it does not exist or holds no mask, or two files name one frame.
[[nodiscard]] std::vector<ObjectMaskFile> list_object_masks(const std::filesystem::path& folder);

/// The mask as CV_8U, 255 on objects and 0 elsewhere. Throws InputError naming the file
/// when it cannot be read.
[[nodiscard]] cv::Mat read_object_mask(const ObjectMaskFile& file);

}  // namespace egotrack
