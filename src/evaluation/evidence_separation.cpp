#include "egotrack/evaluation/evidence_separation.hpp"

#include <algorithm>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

namespace egotrack {
namespace {

/// 0 exactly has bin 0 (most evidence models leave most pixels at 0, and a tie there must not
/// blur the percentiles); (0, 1] spreads over the rest.
inline int bin_of(float v) {
  if (!(v > 0.0f)) return 0;
  const int b = 1 + static_cast<int>(std::min(1.0f, v) * static_cast<float>(EvidenceSeparation::kBins - 2));
  return std::min(b, EvidenceSeparation::kBins - 1);
}

inline double value_of(int bin) {
  return bin == 0 ? 0.0 : (bin - 0.5) / static_cast<double>(EvidenceSeparation::kBins - 2);
}

/// The bin holding the q-quantile of `h` (total n > 0).
template <class H>
int quantile_bin(const H& h, double n, double q) {
  double c = 0.0;
  for (int b = 0; b < EvidenceSeparation::kBins; ++b) {
    c += static_cast<double>(h[b]);
    if (c >= q * n) return b;
  }
  return EvidenceSeparation::kBins - 1;
}

template <class H>
double share_above(const H& h, int bin) {
  double n = 0.0, above = 0.0;
  for (int b = 0; b < EvidenceSeparation::kBins; ++b) {
    n += static_cast<double>(h[b]);
    if (b > bin) above += static_cast<double>(h[b]);
  }
  return n > 0 ? above / n : 0.0;
}

}  // namespace

EvidenceSeparation::EvidenceSeparation(int band, int min_object_pixels)
    : band_(std::max(0, band)),
      min_object_pixels_(std::max(1, min_object_pixels)),
      object_(kBins, 0),
      background_(kBins, 0),
      kernel_(cv::getStructuringElement(cv::MORPH_RECT, {2 * std::max(0, band) + 1, 2 * std::max(0, band) + 1})) {}

void EvidenceSeparation::add(const MotionEvidence& evidence, const cv::Mat& object_mask,
                             std::span<const cv::Rect2d> objects) {
  if (object_mask.type() != CV_8UC1) throw std::invalid_argument("evidence separation: the object mask must be CV_8U");
  if (object_mask.size() != evidence.diff.size() || evidence.valid.size() != evidence.diff.size()) {
    throw std::invalid_argument("evidence separation: the object mask's size is not the evidence's");
  }
  ++frames_;
  if (band_ > 0) {
    cv::dilate(object_mask, near_, kernel_);
  } else {
    near_ = object_mask;
  }
  const cv::Rect frame_rect({0, 0}, object_mask.size());
  std::vector<cv::Rect> boxes;
  for (const auto& o : objects) {
    const cv::Rect r = cv::Rect(cv::Point(cvRound(o.x), cvRound(o.y)), cv::Point(cvRound(o.br().x), cvRound(o.br().y))) &
                       frame_rect;
    if (r.area() > 0 && cv::countNonZero(object_mask(r)) >= min_object_pixels_) boxes.push_back(r);
  }
  const std::size_t first_box = per_object_.size();
  per_object_.resize(first_box + boxes.size(), Histogram{});
  for (int y = 0; y < object_mask.rows; ++y) {
    const float* d = evidence.diff.ptr<float>(y);
    const uchar* v = evidence.valid.ptr<uchar>(y);
    const uchar* m = object_mask.ptr<uchar>(y);
    const uchar* n = near_.ptr<uchar>(y);
    for (int x = 0; x < object_mask.cols; ++x) {
      if (!v[x]) continue;
      const int b = bin_of(d[x]);
      if (m[x]) {
        ++object_[b];
        sum_object_ += d[x];
        for (std::size_t i = 0; i < boxes.size(); ++i) {
          if (boxes[i].contains({x, y})) ++per_object_[first_box + i][b];
        }
      } else if (!n[x]) {
        ++background_[b];
        sum_background_ += d[x];
      }
    }
  }
}

EvidenceSeparationReport EvidenceSeparation::report() const {
  EvidenceSeparationReport r;
  r.frames = frames_;
  for (int b = 0; b < kBins; ++b) r.object_pixels += static_cast<long long>(object_[b]);
  for (int b = 0; b < kBins; ++b) r.background_pixels += static_cast<long long>(background_[b]);
  r.objects = static_cast<int>(per_object_.size());
  if (r.background_pixels == 0) return r;
  const double nb = static_cast<double>(r.background_pixels), no = static_cast<double>(r.object_pixels);
  const int b95 = quantile_bin(background_, nb, 0.95), b99 = quantile_bin(background_, nb, 0.99);
  r.background_p95 = value_of(b95);
  r.background_p99 = value_of(b99);
  r.mean_background = sum_background_ / nb;
  for (const auto& h : per_object_) {
    if (share_above(h, b99) > 0.5) ++r.objects_lit;
  }
  if (r.object_pixels == 0) return r;
  r.above_p95 = share_above(object_, b95);
  r.above_p99 = share_above(object_, b99);
  r.mean_object = sum_object_ / no;
  // Mann-Whitney over the bins: background below, plus half of the ties.
  double below = 0.0, wins = 0.0;
  for (int b = 0; b < kBins; ++b) {
    const double o = static_cast<double>(object_[b]), g = static_cast<double>(background_[b]);
    wins += o * (below + 0.5 * g);
    below += g;
  }
  r.auc = wins / (no * nb);
  return r;
}

std::string evidence_separation_json(const EvidenceSeparationReport& r) {
  const nlohmann::json j{{"frames", r.frames},
                         {"object_pixels", r.object_pixels},
                         {"background_pixels", r.background_pixels},
                         {"auc", r.auc},
                         {"background_p95", r.background_p95},
                         {"background_p99", r.background_p99},
                         {"above_p95", r.above_p95},
                         {"above_p99", r.above_p99},
                         {"mean_object", r.mean_object},
                         {"mean_background", r.mean_background},
                         {"objects_lit", r.objects_lit},
                         {"objects", r.objects}};
  return j.dump();
}

}  // namespace egotrack
