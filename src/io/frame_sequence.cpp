#include "egotrack/io/frame_sequence.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <system_error>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "core/format.hpp"
#include "io/image_file.hpp"

namespace egotrack {

namespace fs = std::filesystem;

void validate(const FrameSequenceOptions& o) {
  if (o.stride < 1) throw ConfigError(fmt::format("frames.stride ({}) must be >= 1", o.stride));
  if (o.first < 1) throw ConfigError(fmt::format("frames.first ({}) must be >= 1 (frames count from 1)", o.first));
  if (!(o.fps >= 0.0 && o.fps < 1000.0))
    throw ConfigError(fmt::format("frames.fps ({}) must be 0 (nominal 30) or in (0, 1000)", o.fps));
  if (o.last != 0 && o.last < o.first)
    throw ConfigError(fmt::format("frames.last ({}) must be 0 (to the end) or >= frames.first ({})", o.last, o.first));
  const bool keep = o.resize.width == 0 && o.resize.height == 0;
  if (o.max_width != 0 && (o.max_width < 16 || o.max_width > 16384))
    throw ConfigError(fmt::format("frames.max_width ({}) must be 0 (keep) or in [16, 16384]", o.max_width));
  if (!keep && (o.resize.width < 8 || o.resize.height < 8 || o.resize.width > 16384 || o.resize.height > 16384))
    throw ConfigError(fmt::format("frames.resize ({}x{}) must be 0x0 (keep) or each side in [8, 16384]",
                                  o.resize.width, o.resize.height));
}

bool FrameSequence::has_image_extension(const fs::path& name) {
  std::string ext = name.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* e : {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".bmp", ".tif", ".tiff"}) {
    if (ext == e) return true;
  }
  return false;
}

bool FrameSequence::natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      // Compare digit runs as numbers of any length: skip leading zeros, then longer is
      // larger, then lexicographic.
      std::size_t ia = i, jb = j;
      while (ia < a.size() && std::isdigit(static_cast<unsigned char>(a[ia]))) ++ia;
      while (jb < b.size() && std::isdigit(static_cast<unsigned char>(b[jb]))) ++jb;
      std::size_t sa = i, sb = j;
      while (sa + 1 < ia && a[sa] == '0') ++sa;
      while (sb + 1 < jb && b[sb] == '0') ++sb;
      const std::string_view na(a.data() + sa, ia - sa), nb(b.data() + sb, jb - sb);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ia;
      j = jb;
      continue;
    }
    const char ca = static_cast<char>(std::tolower(static_cast<unsigned char>(a[i])));
    const char cb = static_cast<char>(std::tolower(static_cast<unsigned char>(b[j])));
    if (ca != cb) return ca < cb;
    ++i;
    ++j;
  }
  if ((a.size() - i) != (b.size() - j)) return (a.size() - i) < (b.size() - j);
  return a < b;  // equal in natural order (e.g. "a01" vs "a1"): any fixed order
}

std::vector<fs::path> FrameSequence::list_images(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) throw InputError(fmt::format("{}: cannot read folder: {}", folder.string(), ec.message()));
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.front() == '.') continue;
    std::error_code e2;
    if (!entry.is_regular_file(e2)) continue;
    if (!has_image_extension(entry.path())) continue;
    files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& x, const fs::path& y) {
    return natural_less(x.filename().string(), y.filename().string());
  });
  return files;
}

namespace {

bool has_image_subfolder(const fs::path& folder, int depth) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code e2;
    if (name.empty() || name.front() == '.' || !entry.is_directory(e2)) continue;
    try {
      if (!FrameSequence::list_images(entry.path()).empty()) return true;
    } catch (const InputError&) {
      continue;
    }
    if (depth > 1 && has_image_subfolder(entry.path(), depth - 1)) return true;
  }
  return false;
}

}  // namespace

bool FrameSequence::is_dataset_root(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return false;
  try {
    if (!list_images(folder).empty()) return false;
  } catch (const InputError&) {
    return false;
  }
  return has_image_subfolder(folder, 2);
}

struct FrameSequence::Impl {
  fs::path input;
  FrameSequenceOptions options;
  bool video = false;
  double fps = 30.0;
  std::function<void(const std::string&)> warn = [](const std::string& msg) {
    std::fprintf(stderr, "egotrack: warning: %s\n", msg.c_str());
  };

  // Images: the selected files and their 1-based positions.
  std::vector<fs::path> files;
  std::vector<int> positions;
  std::size_t cursor = 0;

  // A ImageSource (positions counted like a video's).
  std::unique_ptr<ImageSource> custom;
  SourceImage image;  // reused

  // Video.
  cv::VideoCapture capture;
  int video_count = 0;  // CAP_PROP_FRAME_COUNT, 0 when unknown
  int video_pos = 0;    // frames consumed (grabbed) so far
  bool video_done = false;
  cv::Mat raw;          // decoded video frame before resize, reused

  // The size every frame must have (of the first frame read, before resize).
  cv::Size expected;
  fs::path expected_from;

  // Fills `f` from `color` (the decoded input image), reusing f's buffers where it can.
  void make_frame(const cv::Mat& color, int index, const std::string& source, Frame& f,
                  std::optional<double> stamp = std::nullopt) {
    if (expected.empty()) {
      expected = color.size();
      expected_from = source;
      // The working size, fixed by the first frame: wide input is scaled to max_width.
      if (options.resize.empty() && options.max_width > 0 && color.cols > options.max_width) {
        options.resize = {options.max_width,
                          std::max(8, static_cast<int>(std::lround(static_cast<double>(color.rows) * options.max_width /
                                                                   color.cols)))};
        if (color.data == f.color.data) {  // a video decoded into f.color: resize from a copy
          color.copyTo(raw);
          make_frame(raw, index, source, f);
          return;
        }
      }
    } else if (color.size() != expected) {
      throw InputError(fmt::format("{}: frame size {} differs from {} of {}", source, size_text(color.size()),
                                   size_text(expected), expected_from.string()));
    }
    f.index = index;
    f.timestamp = stamp ? *stamp : index / fps;
    f.source = source;
    if (!options.resize.empty() && options.resize != color.size()) {
      const bool shrink = options.resize.area() < color.size().area();
      cv::resize(color, f.color, options.resize, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    } else if (color.data != f.color.data) {
      f.color = color;
    }
    cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
  }

  bool next_image(Frame& f) {
    while (cursor < files.size()) {
      const fs::path& file = files[cursor];
      const int index = positions[cursor];
      ++cursor;
      // A file cut short decodes "fine" (libjpeg fills the rest grey and only prints a
      // warning), so its end marker is checked first; that also tells an unreadable file
      // from a corrupt one.
      if (const auto problem = image_file_problem(file)) {
        const std::string msg = fmt::format("{}: {}", file.string(), *problem);
        if (options.strict) throw InputError(msg);
        warn(msg + ", skipped");
        continue;
      }
      // imread always allocates (OpenCV 4.6 has no imread into a given Mat).
      cv::Mat color = cv::imread(file.string(), cv::IMREAD_COLOR);
      if (color.empty()) {
        const std::string msg = fmt::format("{}: cannot read image (corrupt or not an image)", file.string());
        if (options.strict) throw InputError(msg);
        warn(msg + ", skipped");
        continue;
      }
      make_frame(color, index, file.string(), f);
      return true;
    }
    return false;
  }

  // The next wanted position of a video or an ImageSource (first, first + stride, ...), or 0
  // past `last`.
  int next_wanted() {
    const int want = video_pos < options.first
                         ? options.first
                         : options.first + ((video_pos - options.first) / options.stride + 1) * options.stride;
    if (options.last != 0 && want > options.last) {
      video_done = true;
      return 0;
    }
    return want;
  }

  bool next_custom(Frame& f) {
    while (!video_done) {
      const int want = next_wanted();
      if (want == 0) return false;
      while (video_pos < want - 1) {
        if (!custom->skip()) return end_of_video();
        ++video_pos;
      }
      if (!custom->read(image)) return end_of_video();
      ++video_pos;
      if (image.color.empty()) {
        const std::string msg = fmt::format("{}: {}", image.source, image.problem.empty() ? "unreadable image" : image.problem);
        if (options.strict) throw InputError(msg);
        warn(msg + ", skipped");
        continue;
      }
      if (image.color.channels() == 1) cv::cvtColor(image.color.clone(), image.color, cv::COLOR_GRAY2BGR);
      make_frame(image.color, want, image.source, f, image.stamp);
      return true;
    }
    return false;
  }

  bool next_video(Frame& f) {
    if (video_done) return false;
    const int want = next_wanted();
    if (want == 0) return false;
    // Skip without decoding (grab), then decode the wanted frame.
    while (video_pos < want - 1) {
      if (!capture.grab()) return end_of_video();
      ++video_pos;
    }
    // Decode straight into the caller's buffer when no resize follows, else into ours.
    cv::Mat& target = options.resize.empty() ? f.color : raw;
    if (!capture.read(target) || target.empty()) return end_of_video();
    ++video_pos;
    if (target.channels() == 1) cv::cvtColor(target.clone(), target, cv::COLOR_GRAY2BGR);
    make_frame(target, want, input.string(), f);
    return true;
  }

  bool end_of_video() {
    video_done = true;
    if (video_count > 0 && video_pos < video_count && (options.last == 0 || video_pos < options.last)) {
      const std::string msg = fmt::format("{}: video ended after {} frames, its header said {}", input.string(),
                                          video_pos, video_count);
      if (options.strict) throw InputError(msg + " (--strict)");
      warn(msg);
    }
    return false;
  }
};

FrameSequence::FrameSequence(const fs::path& input, FrameSequenceOptions options) : impl_(std::make_unique<Impl>()) {
  validate(options);
  auto& d = *impl_;
  d.input = input;
  d.options = options;
  if (options.fps > 0) d.fps = options.fps;
  std::error_code ec;
  if (input.empty() || !fs::exists(input, ec)) throw InputError(fmt::format("{}: no such file or folder", input.string()));

  std::vector<fs::path> all;
  if (fs::is_directory(input, ec)) {
    all = list_images(input);
    if (all.empty()) {
      if (is_dataset_root(input))
        throw InputError(fmt::format("{}: no images here, but its subfolders have some: a dataset root; "
                                     "give one sequence folder",
                                     input.string()));
      throw InputError(fmt::format("{}: no images in folder (png, jpg, jpeg, ppm, pgm, bmp, tif, tiff)", input.string()));
    }
  } else if (has_image_extension(input)) {
    all.push_back(input);
  } else {
    d.video = true;
    if (!d.capture.open(input.string(), cv::CAP_ANY) || !d.capture.isOpened())
      throw InputError(fmt::format("{}: cannot open video (not a video, or no decoder for it)", input.string()));
    const double count = d.capture.get(cv::CAP_PROP_FRAME_COUNT);
    d.video_count = std::isfinite(count) && count > 0 ? static_cast<int>(count) : 0;
    const double fps = d.capture.get(cv::CAP_PROP_FPS);
    if (options.fps <= 0 && std::isfinite(fps) && fps > 0 && fps < 1000) d.fps = fps;  // options.fps wins
    return;
  }
  const int n = static_cast<int>(all.size());
  if (options.first > n)
    throw ConfigError(fmt::format("frames.first ({}) is beyond the last frame ({}) of {}", options.first, n, input.string()));
  const int last = options.last == 0 ? n : std::min(options.last, n);
  for (int p = options.first; p <= last; p += options.stride) {
    d.files.push_back(all[static_cast<std::size_t>(p - 1)]);
    d.positions.push_back(p);
  }
}

FrameSequence::FrameSequence(std::unique_ptr<ImageSource> source, const fs::path& name, FrameSequenceOptions options)
    : impl_(std::make_unique<Impl>()) {
  validate(options);
  if (!source) throw InputError(fmt::format("{}: no frame source", name.string()));
  auto& d = *impl_;
  d.input = name;
  d.options = options;
  d.video = true;  // counted, skipped and ended like a video
  d.video_count = source->count();
  if (options.fps > 0) d.fps = options.fps;
  const double fps = source->fps();
  if (options.fps <= 0 && std::isfinite(fps) && fps > 0 && fps < 1000) d.fps = fps;  // options.fps wins
  d.custom = std::move(source);
}

FrameSequence::~FrameSequence() = default;
FrameSequence::FrameSequence(FrameSequence&&) noexcept = default;
FrameSequence& FrameSequence::operator=(FrameSequence&&) noexcept = default;

bool FrameSequence::next(Frame& frame) {
  if (impl_->custom) return impl_->next_custom(frame);
  return impl_->video ? impl_->next_video(frame) : impl_->next_image(frame);
}

std::optional<Frame> FrameSequence::next() {
  Frame f;
  if (!next(f)) return std::nullopt;
  return f;
}

int FrameSequence::size() const {
  const auto& d = *impl_;
  if (!d.video) return static_cast<int>(d.files.size());
  if (d.video_count == 0) return 0;
  const int last = d.options.last == 0 ? d.video_count : std::min(d.options.last, d.video_count);
  if (last < d.options.first) return 0;
  return (last - d.options.first) / d.options.stride + 1;
}

bool FrameSequence::is_video() const { return impl_->video && !impl_->custom; }
const fs::path& FrameSequence::path() const { return impl_->input; }
cv::Size FrameSequence::input_size() const { return impl_->expected; }

cv::Point2d FrameSequence::to_input_scale() const {
  const auto& d = *impl_;
  if (d.expected.empty() || d.options.resize.empty()) return {1.0, 1.0};
  return {static_cast<double>(d.expected.width) / d.options.resize.width,
          static_cast<double>(d.expected.height) / d.options.resize.height};
}

double FrameSequence::fps() const { return impl_->fps; }

void FrameSequence::set_warning_handler(std::function<void(const std::string&)> handler) {
  if (handler) impl_->warn = std::move(handler);
  else impl_->warn = [](const std::string&) {};
}

}  // namespace egotrack
