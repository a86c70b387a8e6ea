#include "egotrack/io/object_masks.hpp"

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>
#include <vector>
#include <system_error>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace fs = std::filesystem;
namespace {

bool is_mask_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".pgm" || ext == ".ppm" || ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

/// The mask a file name describes, or nullopt when it names no frame (see the header's table).
std::optional<ObjectMaskFile> parse_name(const fs::path& p) {
  std::string stem = p.stem().string();
  MaskConvention convention = MaskConvention::NonZero;
  constexpr std::string_view gt = "_gt";
  if (stem.size() > gt.size() && stem.compare(stem.size() - gt.size(), gt.size(), gt) == 0) {
    stem.resize(stem.size() - gt.size());
    convention = MaskConvention::BelowWhite;
  }
  std::size_t start = stem.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
  const std::size_t digits = stem.size() - start;
  if (digits == 0 || digits > 9) return std::nullopt;
  const int number = std::stoi(stem.substr(start));
  // DAVIS names its masks like its frames, from 00000: those are 0-based.
  const bool zero_based = start == 0 && convention == MaskConvention::NonZero;
  return ObjectMaskFile{zero_based ? number + 1 : number, p, convention};
}

/// FBMS draws some objects as an outline with a white interior (bear02), and the outline
/// has gaps of several pixels: what it encloses is the object. The outline is closed
/// (dilated by a radius, filled from the frame's border, eroded back) at the smallest radius
/// at which that encloses a region (the closed area more than twice the closed outline's
/// own; on bear02 it jumps from about 1x to 5-30x when the outline shuts). A mask that is
/// already a region, or an outline that shuts at no radius up to 48 px (cut by the frame's
/// edge), stays as it is.
void fill_outlines(cv::Mat& mask) {
  if (cv::countNonZero(mask) == 0) return;
  cv::Mat grown, outside, filled;
  for (int r = 1; r <= 48; ++r) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1});
    cv::dilate(mask, grown, k);
    cv::copyMakeBorder(grown, outside, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    // 4-connected: a diagonal step of a 1-pixel outline does not let the background through.
    cv::floodFill(outside, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
    cv::compare(outside(cv::Rect(1, 1, mask.cols, mask.rows)), 128, filled, cv::CMP_NE);
    cv::erode(filled, filled, k);
    cv::erode(grown, grown, k);
    if (cv::countNonZero(filled) > 2 * cv::countNonZero(grown)) {
      mask |= filled;
      return;
    }
  }
}

}  // namespace

std::vector<ObjectMaskFile> list_object_masks(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(fmt::format("{}: no such folder (--masks)", folder.string()));
  fs::path dir = folder;
  for (const char* sub : {"Annotations", "GroundTruth", "masks"}) {
    if (fs::is_directory(folder / sub, ec)) {
      dir = folder / sub;
      break;
    }
  }
  std::vector<ObjectMaskFile> out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec) || !is_mask_image(e.path())) continue;
    if (auto m = parse_name(e.path())) out.push_back(std::move(*m));
  }
  if (ec) throw InputError(fmt::format("{}: cannot list the folder: {}", dir.string(), ec.message()));
  if (out.empty()) {
    throw InputError(fmt::format("{}: no object masks (png, pgm, ... named by frame number: 00000.png, "
                                 "seq_0001_gt.pgm, frame_000001.png)",
                                 dir.string()));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i].frame == out[i - 1].frame) {
      throw InputError(fmt::format("{} and {} are both masks of frame {}", out[i - 1].path.string(),
                                   out[i].path.string(), out[i].frame));
    }
  }
  return out;
}

cv::Mat read_object_mask(const ObjectMaskFile& file) {
  cv::Mat raw = cv::imread(file.path.string(), cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
  if (raw.empty()) throw InputError(fmt::format("{}: cannot read the mask", file.path.string()));
  if (raw.depth() != CV_8U) throw InputError(fmt::format("{}: the mask is not 8-bit", file.path.string()));
  if (raw.channels() > 1) {
    // A colour mask (DAVIS's palette, FBMS's .ppm): a pixel is an object where any channel
    // differs from the background; grey conversion could round a dark colour to 0.
    std::vector<cv::Mat> ch;
    cv::split(raw, ch);
    raw = ch[0];
    const bool white_background = file.convention == MaskConvention::BelowWhite;
    for (std::size_t i = 1; i < std::min<std::size_t>(ch.size(), 3); ++i) {
      raw = white_background ? cv::Mat(cv::min(raw, ch[i])) : cv::Mat(cv::max(raw, ch[i]));
    }
  }
  cv::Mat mask;
  if (file.convention == MaskConvention::BelowWhite) {
    cv::compare(raw, 255, mask, cv::CMP_LT);
    fill_outlines(mask);
  } else {
    cv::compare(raw, 0, mask, cv::CMP_GT);
  }
  return mask;
}

}  // namespace egotrack
