#pragma once
/// @file image_source.hpp
/// Image sources that FrameSequence does not open itself (a rosbag's image topic, a camera
/// driver's buffer, ...): the source only decodes images in order; FrameSequence applies
/// first / last / stride, the resize, the size check and the unreadable-image policy to it, so
/// every source behaves as a folder or a video does.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace egotrack {

/// One image as an ImageSource decodes it.
struct SourceImage {
  cv::Mat color;                ///< BGR CV_8UC3 (or grey CV_8UC1); empty when unreadable.
  std::optional<double> stamp;  ///< Seconds, when the source has time stamps (else index / fps).
  std::string source;           ///< What messages name ("run.bag:/camera/image_raw #12").
  std::string problem;          ///< Why `color` is empty: skipped with a warning, or an error when strict.
};

/// An ordered source of raw images (one at a time, with stamps) under FrameSequence.
class ImageSource {
 public:
  virtual ~ImageSource() = default;
  /// Decodes the next image into `out` (reusing its buffer where it can); false at the end.
  virtual bool read(SourceImage& out) = 0;
  /// Passes over the next image without decoding it where the source can; false at the end.
  virtual bool skip() {
    SourceImage ignored;
    return read(ignored);
  }
  /// How many images the source holds; 0 when it does not know.
  [[nodiscard]] virtual int count() const { return 0; }
  /// Its nominal frame rate; 0 when it does not know (FrameSequence then says 30).
  [[nodiscard]] virtual double fps() const { return 0.0; }
};

}  // namespace egotrack
