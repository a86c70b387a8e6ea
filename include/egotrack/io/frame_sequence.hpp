#pragma once
/// @file frame_sequence.hpp
/// Frame sources: a folder of images (natural sort: img_2.png before img_10.png), a single
/// image file, a video file (cv::VideoCapture), or any ImageSource (io/image_source.hpp: a
/// rosbag's image topic through the ROS build's ros/bag_source.hpp).

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/io/frame_source.hpp"
#include "egotrack/io/image_source.hpp"

namespace egotrack {

/// Which frames to take and how. Frame::index is always the 1-based position in the input
/// before the stride: first = 3, stride = 2 yields frames 3, 5, 7, ...
struct FrameSequenceOptions {
  int stride = 1;       ///< Take every stride-th frame, >= 1.
  int first = 1;        ///< First frame (1-based position in the input), >= 1.
  int last = 0;         ///< Last frame, inclusive; 0 = to the end; else >= first.
  cv::Size resize{};    ///< Resize every frame to this (0x0 = keep the input size).
  /// Without `resize`: input wider than this is scaled down to this width, the aspect kept
  /// (the working size, TrackerConfig::working_width); 0 = keep the input size.
  int max_width = 0;
  bool strict = false;  ///< An unreadable image is an InputError instead of a skipped frame.
  double fps = 0.0;     ///< Frame rate over the input's own (seqinfo.ini, --fps); 0 = the input's, else 30.
};

/// Checks options; throws ConfigError naming the key ("frames.stride (0) must be >= 1").
void validate(const FrameSequenceOptions& options);

/// Reads frames one by one, converting to grey once per frame.
///
/// Errors (InputError, one line naming the file and the problem): missing path, a folder
/// without images (with a hint when it is a dataset root), a video that cannot be opened,
/// an image whose size differs from the first frame's (both sizes named). An unreadable or
/// corrupt image is skipped with a warning through the warning handler (default: a line on
/// stderr), or is an InputError with `strict`.
/// `box` scaled by `scale` (see FrameSequence::to_input_scale).
[[nodiscard]] inline cv::Rect2d scale_box(const cv::Rect2d& box, cv::Point2d scale) {
  return {box.x * scale.x, box.y * scale.y, box.width * scale.x, box.height * scale.y};
}

class FrameSequence final : public FrameSource {
 public:
  /// Opens a folder of images, an image file or a video file. Throws InputError (bad input)
  /// or ConfigError (bad options, or `first` beyond the end of a folder).
  explicit FrameSequence(const std::filesystem::path& input, FrameSequenceOptions options = {});
  /// Reads `source` (not null) with the same options and checks; `name` is what path() says.
  /// Frame::timestamp is the source's stamp where it has one.
  FrameSequence(std::unique_ptr<ImageSource> source, const std::filesystem::path& name,
                FrameSequenceOptions options = {});
  ~FrameSequence() override;
  FrameSequence(FrameSequence&&) noexcept;
  FrameSequence& operator=(FrameSequence&&) noexcept;

  /// The next frame (color CV_8UC3 BGR and gray CV_8UC1, resized if asked), or nullopt at
  /// the end. Frame::timestamp = index / fps() (or the source's stamp); Frame::source = the
  /// image file, the video, or what the ImageSource names.
  [[nodiscard]] std::optional<Frame> next();
  /// Like next(), but fills `frame` reusing its color/gray buffers when the size matches
  /// (a video decodes straight into them): no fresh memory per frame. Returns false at the
  /// end. Precondition: nobody else holds a shallow copy of frame.color / frame.gray (cv::Mat
  /// shares data) — ping-pong two Frames (prev, cur) and swap them instead.
  bool next(Frame& frame) override;
  /// How many frames it will yield: for a folder the selected images (fewer if some turn out
  /// unreadable); for a video computed from CAP_PROP_FRAME_COUNT (0 when the video does not
  /// say).
  [[nodiscard]] int size() const override;
  [[nodiscard]] bool is_video() const;
  /// The input as given.
  [[nodiscard]] const std::filesystem::path& path() const;
  /// Frames per second: options.fps when set, else the video's CAP_PROP_FPS (or the image
  /// source's), else 30 (nominal) when nothing says.
  [[nodiscard]] double fps() const override;
  /// The size of the input frames before any resize; empty until the first frame is read.
  [[nodiscard]] cv::Size input_size() const;
  /// Factors (x, y) that carry a point of the delivered (resized) frames back to the input's
  /// pixels: (1, 1) without resize (or max_width scaling) or before the first frame.
  [[nodiscard]] cv::Point2d to_input_scale() const override;
  /// Where warnings (skipped images, a video shorter than its header said) go.
  void set_warning_handler(std::function<void(const std::string&)> handler) override;

  /// The image files of a folder (png, jpg, jpeg, ppm, pgm, bmp, tif, tiff, any case; hidden
  /// files and other files ignored), in natural order of their names. Empty when none;
  /// throws InputError when the folder cannot be read.
  [[nodiscard]] static std::vector<std::filesystem::path> list_images(const std::filesystem::path& folder);
  /// True for a folder without images of its own whose subfolders (up to two levels down)
  /// hold images: a dataset root such as PARSE-27k's, not a sequence.
  [[nodiscard]] static bool is_dataset_root(const std::filesystem::path& folder);
  /// Whether `name`'s extension is one of the image extensions above (case-insensitive).
  [[nodiscard]] static bool has_image_extension(const std::filesystem::path& name);
  /// Natural order of two file names: digit runs compare as numbers ("img_2" < "img_10").
  [[nodiscard]] static bool natural_less(const std::string& a, const std::string& b);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
