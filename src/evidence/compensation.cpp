#include "egotrack/evidence/compensation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack {
namespace {

// OpenCV's default border (BORDER_REFLECT_101) for an index one step outside [0, n).
int reflect101(int i, int n) {
  if (n == 1) return 0;
  return i < 0 ? -i : i >= n ? 2 * n - 2 - i : i;
}

// I_d in one pass over the images: |cur - warped| / 255 where valid (0 or 255) and above
// `floor8` grey levels, times the gradient weight g0 / (g0 + |Sobel(warped)| / 8) when
// Gradient (3x3 Sobel, borders as OpenCV's default). Why one pass: absdiff, the mask, the
// threshold, the conversion, two Sobel images and the weighting were seven passes and two
// 16-bit images. The interior runs 16 pixels at a time in OpenCV's universal intrinsics (the
// compiler does not vectorise sqrtf under -fmath-errno); every operation is exact or
// IEEE-rounded in the same order as the scalar border code, so the values equal the old
// passes' bit for bit (tracks.txt unchanged on the sample, DAVIS car-shadow and FBMS).
template <bool Gradient>
void difference(const cv::Mat& cur, const cv::Mat& warped, const cv::Mat& valid, double floor8, float g0,
                cv::Mat& out) {
  const int rows = cur.rows, cols = cur.cols;
  const auto floor = static_cast<int>(std::floor(floor8));  // keep d > floor8, d an integer
  constexpr float kScale = 1.0f / 255.0f;
  for (int y = 0; y < rows; ++y) {
    const uchar* c = cur.ptr<uchar>(y);
    const uchar* w = warped.ptr<uchar>(y);
    const uchar* up = warped.ptr<uchar>(reflect101(y - 1, rows));
    const uchar* dn = warped.ptr<uchar>(reflect101(y + 1, rows));
    const uchar* v = valid.ptr<uchar>(y);
    float* d = out.ptr<float>(y);
    auto pixel = [&](int x, int xl, int xr) {
      const int a = std::abs(static_cast<int>(c[x]) - static_cast<int>(w[x]));
      float value = v[x] != 0 && a > floor ? static_cast<float>(a) * kScale : 0.0f;
      if constexpr (Gradient) {
        const int gx = (up[xr] + 2 * w[xr] + dn[xr]) - (up[xl] + 2 * w[xl] + dn[xl]);
        const int gy = (dn[xl] + 2 * dn[x] + dn[xr]) - (up[xl] + 2 * up[x] + up[xr]);
        const auto fx = static_cast<float>(gx), fy = static_cast<float>(gy);
        const float g = 0.125f * std::sqrt(fx * fx + fy * fy);  // the Sobel kernel sums to 8
        value *= g0 / (g0 + g);
      }
      d[x] = value;
    };
    pixel(0, reflect101(-1, cols), reflect101(1, cols));
    int x = 1;
#if CV_SIMD128
    const cv::v_uint8x16 zero = cv::v_setzero_u8(), above = cv::v_setall_u8(static_cast<uchar>(std::clamp(floor, 0, 255)));
    const cv::v_float32x4 scale = cv::v_setall_f32(kScale), vg0 = cv::v_setall_f32(g0), eighth = cv::v_setall_f32(0.125f);
    // The two 16-bit halves of 16 bytes, as signed.
    auto halves = [](const uchar* p, cv::v_int16x8& lo, cv::v_int16x8& hi) {
      cv::v_uint16x8 l, h;
      cv::v_expand(cv::v_load(p), l, h);
      lo = cv::v_reinterpret_as_s16(l), hi = cv::v_reinterpret_as_s16(h);
    };
    for (; x + 16 <= cols - 1; x += 16) {
      cv::v_uint8x16 a = cv::v_absdiff(cv::v_load(c + x), cv::v_load(w + x));
      a = a & ((cv::v_load(v + x) != zero) & (a > above));
      cv::v_uint16x8 a16[2];
      cv::v_expand(a, a16[0], a16[1]);
      cv::v_int16x8 gx[2], gy[2];
      if constexpr (Gradient) {
        cv::v_int16x8 ul[2], uc[2], ur[2], wl[2], wr[2], dl[2], dc[2], dr[2];
        halves(up + x - 1, ul[0], ul[1]), halves(up + x, uc[0], uc[1]), halves(up + x + 1, ur[0], ur[1]);
        halves(w + x - 1, wl[0], wl[1]), halves(w + x + 1, wr[0], wr[1]);
        halves(dn + x - 1, dl[0], dl[1]), halves(dn + x, dc[0], dc[1]), halves(dn + x + 1, dr[0], dr[1]);
        for (int h = 0; h < 2; ++h) {  // |values| <= 1020: exact in 16 bits
          gx[h] = (ur[h] + wr[h] + wr[h] + dr[h]) - (ul[h] + wl[h] + wl[h] + dl[h]);
          gy[h] = (dl[h] + dc[h] + dc[h] + dr[h]) - (ul[h] + uc[h] + uc[h] + ur[h]);
        }
      }
      for (int h = 0; h < 2; ++h) {
        cv::v_uint32x4 a32[2];
        cv::v_expand(a16[h], a32[0], a32[1]);
        cv::v_int32x4 gx32[2], gy32[2];
        if constexpr (Gradient) cv::v_expand(gx[h], gx32[0], gx32[1]), cv::v_expand(gy[h], gy32[0], gy32[1]);
        for (int q = 0; q < 2; ++q) {
          cv::v_float32x4 value = cv::v_cvt_f32(cv::v_reinterpret_as_s32(a32[q])) * scale;
          if constexpr (Gradient) {
            const cv::v_float32x4 fx = cv::v_cvt_f32(gx32[q]), fy = cv::v_cvt_f32(gy32[q]);
            const cv::v_float32x4 g = eighth * cv::v_sqrt(fx * fx + fy * fy);
            value = value * (vg0 / (vg0 + g));
          }
          cv::v_store(d + x + 8 * h + 4 * q, value);
        }
      }
    }
#endif
    for (; x < cols - 1; ++x) pixel(x, x - 1, x + 1);
    if (cols > 1) pixel(cols - 1, cols - 2, reflect101(cols, cols));
  }
}

// |a - b| / 255 as CV_32F, in one pass (absdiff then convertTo were two).
void raw_difference(const cv::Mat& a, const cv::Mat& b, cv::Mat& out) {
  constexpr float kScale = 1.0f / 255.0f;
  for (int y = 0; y < a.rows; ++y) {
    const uchar* pa = a.ptr<uchar>(y);
    const uchar* pb = b.ptr<uchar>(y);
    float* d = out.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) {
      d[x] = static_cast<float>(std::abs(static_cast<int>(pa[x]) - static_cast<int>(pb[x]))) * kScale;
    }
  }
}

}  // namespace

struct Compensator::Impl {
  CompensationConfig config;
  WarpImager imager;
  MotionEvidence evidence;
  // Reused buffers. The blurred current frame is kept so that the next call, whose prev is
  // this call's cur, does not blur it again.
  cv::Mat blurred_prev, blurred_cur;
  const uchar* blurred_cur_source = nullptr;
  int blurred_cur_index = -1;
  cv::Mat source_mask, erode_kernel;

  explicit Impl(const CompensationConfig& c) : config(c) {
    validate(config);
    if (config.margin > 0) {
      erode_kernel = cv::getStructuringElement(cv::MORPH_RECT, {2 * config.margin + 1, 2 * config.margin + 1});
    }
  }

  void smooth(const Frame& frame, cv::Mat& out) const {
    if (config.blur > 0) {
      cv::GaussianBlur(frame.gray, out, {config.blur, config.blur}, 0.0, 0.0, cv::BORDER_REPLICATE);
    } else {
      frame.gray.copyTo(out);
    }
  }

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (prev.empty() || cur.empty()) throw InputError("compensate: empty frame");
    if (prev.size() != cur.size()) {
      throw InputError("compensate: frame " + std::to_string(cur.index) + " (" + cur.source +
                       ") differs in size from the previous frame");
    }
    // prev was the last cur: reuse its blurred image when it is the same frame.
    if (blurred_cur_index == prev.index && blurred_cur_source == prev.gray.data && !blurred_cur.empty()) {
      std::swap(blurred_prev, blurred_cur);
    } else {
      smooth(prev, blurred_prev);
    }
    smooth(cur, blurred_cur);
    blurred_cur_index = cur.index;
    blurred_cur_source = cur.gray.data;

    auto& ev = evidence;
    ev.frame = cur.index;
    ev.trusted = ego.ok;
    const Warp warp = ego.ok ? ego.warp : Warp::identity(ego.warp.model);
    imager.warp(blurred_prev, warp, ev.warped_prev, &source_mask);
    ev.current = blurred_cur;  // a header: blurred_cur is only written again by the next compute
    if (config.margin > 0) {
      cv::erode(source_mask, ev.valid, erode_kernel, {-1, -1}, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    } else {
      source_mask.copyTo(ev.valid);
    }

    // I_d = |cur - warp(prev)| / 255 inside R; below the noise floor is 0. With gradient
    // suppression, misregistration and parallax (which show up along strong edges of the
    // warped frame) are weighed down: d' = d g0 / (g0 + |grad|), g0 in grey levels.
    ev.diff.create(cur.size(), CV_32F);
    const double floor8 = config.noise_floor * 255.0;
    if (config.gradient_suppression > 0.0) {
      difference<true>(blurred_cur, ev.warped_prev, ev.valid, floor8, static_cast<float>(config.gradient_suppression),
                       ev.diff);
    } else {
      difference<false>(blurred_cur, ev.warped_prev, ev.valid, floor8, 0.0f, ev.diff);
    }
    cv::integral(ev.diff, ev.integral, CV_64F);

    if (config.keep_raw_diff) {
      ev.raw_diff.create(cur.size(), CV_32F);
      raw_difference(blurred_cur, blurred_prev, ev.raw_diff);
    }
    return ev;
  }
};

Compensator::Compensator(const CompensationConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Compensator::~Compensator() = default;
Compensator::Compensator(Compensator&&) noexcept = default;
Compensator& Compensator::operator=(Compensator&&) noexcept = default;

const MotionEvidence& Compensator::compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
  return impl_->compute(prev, cur, ego);
}

const CompensationConfig& Compensator::config() const { return impl_->config; }

MotionEvidence compensate(const Frame& prev, const Frame& cur, const EgoMotion& ego, const CompensationConfig& config) {
  Compensator compensator(config);
  return compensator.compute(prev, cur, ego);
}

}  // namespace egotrack
