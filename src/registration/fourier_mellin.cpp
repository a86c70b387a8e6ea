#include "egotrack/registration/fourier_mellin.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/statistics.hpp"

namespace egotrack {
namespace {

constexpr double kPi = std::numbers::pi;

// 1-D Hann weights, as cv::createHanningWindow builds each axis.
std::vector<float> hann(int n) {
  std::vector<float> w(static_cast<size_t>(n), 1.0f);
  if (n < 2) return w;
  const double k = 2.0 * kPi / (n - 1);
  for (int i = 0; i < n; ++i) w[static_cast<size_t>(i)] = static_cast<float>(0.5 * (1.0 - std::cos(k * i)));
  return w;
}

// Sub-pixel offset of a sinc-shaped peak from its larger neighbour (Foroosh et al. 2002).
double foroosh(double left, double centre, double right) {
  if (centre <= 0) return 0.0;
  return right > left ? right / (right + centre) : -left / (left + centre);
}

cv::Matx33d similarity_about(double scale, double theta, cv::Point2d c) {
  const double a = scale * std::cos(theta), b = scale * std::sin(theta);
  return {a, -b, c.x - a * c.x + b * c.y,  //
          b, a, c.y - b * c.x - a * c.y,   //
          0, 0, 1};
}

cv::Matx33d translation(cv::Point2d t) { return {1, 0, t.x, 0, 1, t.y, 0, 0, 1}; }

cv::Mat affine_part(const cv::Matx33d& H) {
  return (cv::Mat_<double>(2, 3) << H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2));
}

// Weighted least-squares similarity q ~ [a -b; b a] p + t (closed form on centred points).
bool fit_similarity(const std::vector<cv::Point2d>& p, const std::vector<cv::Point2d>& q,
                    const std::vector<double>& w, cv::Matx33d& H) {
  double sw = 0;
  cv::Point2d pm, qm;
  for (size_t i = 0; i < p.size(); ++i) {
    sw += w[i];
    pm += w[i] * p[i];
    qm += w[i] * q[i];
  }
  if (sw <= 0) return false;
  pm /= sw;
  qm /= sw;
  double spp = 0, sa = 0, sb = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const cv::Point2d dp = p[i] - pm, dq = q[i] - qm;
    spp += w[i] * dp.dot(dp);
    sa += w[i] * (dp.x * dq.x + dp.y * dq.y);
    sb += w[i] * (dp.x * dq.y - dp.y * dq.x);
  }
  if (spp < 1e-9) return false;
  const double a = sa / spp, b = sb / spp;
  H = {a, -b, qm.x - (a * pm.x - b * pm.y), b, a, qm.y - (b * pm.x + a * pm.y), 0, 0, 1};
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// PhaseCorrelator

PhaseCorrelator::PhaseCorrelator(cv::Size size, Window window, double whitening)
    : size_(size), whitening_(static_cast<float>(whitening)) {
  if (size.width < 2 || size.height < 2) {
    throw InputError(fmt::format("phase correlation needs at least 2x2 pixels, got {}x{}", size.width, size.height));
  }
  window_.create(size, CV_32F);
  const auto wc = hann(size.width);
  const auto wr = window == Window::Hann ? hann(size.height) : std::vector<float>(static_cast<size_t>(size.height), 1.0f);
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0, radius = std::min(cx, cy);
  for (int y = 0; y < size.height; ++y) {
    auto* row = window_.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      switch (window) {
        case Window::None: row[x] = 1.0f; break;
        case Window::Hann:
        case Window::HannColumns: row[x] = wr[static_cast<size_t>(y)] * wc[static_cast<size_t>(x)]; break;
        case Window::Radial: {
          const double r = std::hypot(x - cx, y - cy) / radius;
          row[x] = r < 1.0 ? static_cast<float>(0.5 * (1.0 + std::cos(kPi * r))) : 0.0f;
          break;
        }
      }
    }
  }
  ramp_x_.resize(static_cast<size_t>(size.width));
  ramp_y_.resize(static_cast<size_t>(size.height));
  for (int k = 0; k < size.width; ++k) {
    const double a = 2.0 * kPi * k / size.width;
    ramp_x_[static_cast<size_t>(k)] = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
  }
  for (int l = 0; l < size.height; ++l) {
    const double a = 2.0 * kPi * l / size.height;
    ramp_y_[static_cast<size_t>(l)] = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
  }
  tmp_.create(size, CV_32F);
  spec_a_.create(size, CV_32FC2);
  spec_b_.create(size, CV_32FC2);
  cps_.create(size, CV_32FC2);
  surface_.create(size, CV_32F);
}

void PhaseCorrelator::flipped_spectrum(const cv::Mat& spec, cv::Mat& out) const {
  CV_Assert(spec.type() == CV_32FC2 && spec.size() == size_);
  out.create(size_, CV_32FC2);
  for (int y = 0; y < size_.height; ++y) {
    const auto* f = spec.ptr<cv::Vec2f>(y);
    auto* g = out.ptr<cv::Vec2f>(y);
    const cv::Vec2f ry = ramp_y_[static_cast<size_t>(y)];
    for (int x = 0; x < size_.width; ++x) {
      const cv::Vec2f rx = ramp_x_[static_cast<size_t>(x)];
      const float pr = rx[0] * ry[0] - rx[1] * ry[1], pi = rx[0] * ry[1] + rx[1] * ry[0];
      const float cr = f[x][0], ci = -f[x][1];  // conj(F)
      g[x] = {pr * cr - pi * ci, pr * ci + pi * cr};
    }
  }
}

void PhaseCorrelator::set_window(const cv::Mat& window) {
  CV_Assert(window.type() == CV_32F && window.size() == size_);
  window.copyTo(window_);
}

void PhaseCorrelator::spectrum(const cv::Mat& img, cv::Mat& spec) {
  CV_Assert(img.type() == CV_32F && img.size() == size_);
  const double mean = cv::mean(img)[0];
  cv::subtract(img, cv::Scalar(mean), tmp_);
  cv::multiply(tmp_, window_, tmp_);
  cv::dft(tmp_, spec, cv::DFT_COMPLEX_OUTPUT);
}

PhasePeak PhaseCorrelator::correlate(const cv::Mat& spec_a, const cv::Mat& spec_b) {
  PhasePeak peak;
  correlate_peaks(spec_a, spec_b, std::span<PhasePeak>(&peak, 1));
  return peak;
}

int PhaseCorrelator::correlate_peaks(const cv::Mat& spec_a, const cv::Mat& spec_b, std::span<PhasePeak> peaks,
                                     int suppress) {
  // Normalised cross-power spectrum B conj(A) / |B conj(A)| (Thoduka et al. Eq. 4).
  cv::mulSpectrums(spec_b, spec_a, cps_, 0, /*conjB=*/true);
  for (int y = 0; y < cps_.rows; ++y) {
    auto* c = cps_.ptr<cv::Vec2f>(y);
    for (int x = 0; x < cps_.cols; ++x) {
      const float m = std::sqrt(c[x][0] * c[x][0] + c[x][1] * c[x][1]);
      float inv = 0.0f;
      if (m > 1e-20f) {
        if (whitening_ == 1.0f) inv = 1.0f / m;
        else if (whitening_ == 0.5f) inv = 1.0f / std::sqrt(m);
        else if (whitening_ != 0.0f) inv = std::pow(m, -whitening_);
        else inv = 1.0f;
      }
      c[x][0] *= inv;
      c[x][1] *= inv;
    }
  }
  cv::dft(cps_, surface_, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);

  const int w = size_.width, h = size_.height;
  auto at = [&](int x, int y) -> float& { return surface_.at<float>((y + h) % h, (x + w) % w); };
  // The noise floor, before any peak is blanked (the peaks themselves are a few of the
  // w * h values, so they barely move it).
  cv::Scalar floor_mean, floor_sd;
  cv::meanStdDev(surface_, floor_mean, floor_sd);
  int found = 0;
  for (auto& out : peaks) {
    cv::Point peak;
    double peak_value = 0;
    cv::minMaxLoc(surface_, nullptr, &peak_value, nullptr, &peak);
    if (found > 0 && peak_value <= 0) break;
    double mass = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) mass += std::max(0.0f, at(peak.x + dx, peak.y + dy));
    // Sub-pixel peak after Foroosh et al. (2002): a shift d between band-limited images
    // makes the phase-correlation surface a sinc around it, so neighbour / (neighbour +
    // peak) is d's fraction. Measured here on 64x64 patches shifted by cubic interpolation:
    // 0.10 px mean error against 0.18 for a parabola through the same samples (which pulls
    // shifts towards whole pixels); on exact shifts 0.03 px (PhaseCorrelatorSubpixelErrorIsSmall).
    const double ox = foroosh(std::max(0.0f, at(peak.x - 1, peak.y)), peak_value, std::max(0.0f, at(peak.x + 1, peak.y)));
    const double oy = foroosh(std::max(0.0f, at(peak.x, peak.y - 1)), peak_value, std::max(0.0f, at(peak.x, peak.y + 1)));
    double sx = peak.x + ox, sy = peak.y + oy;
    if (sx >= w / 2.0) sx -= w;
    if (sy >= h / 2.0) sy -= h;
    out = {{sx, sy}, std::clamp(mass, 0.0, 1.0),
           floor_sd[0] > 0 ? (peak_value - floor_mean[0]) / floor_sd[0] : 0.0};
    ++found;
    if (found < static_cast<int>(peaks.size())) {
      for (int dy = -suppress; dy <= suppress; ++dy)
        for (int dx = -suppress; dx <= suppress; ++dx) at(peak.x + dx, peak.y + dy) = -1e30f;
    }
  }
  return found;
}

PhasePeak PhaseCorrelator::correlate_images(const cv::Mat& a, const cv::Mat& b) {
  spectrum(a, spec_a_);
  spectrum(b, spec_b_);
  return correlate(spec_a_, spec_b_);
}

// ---------------------------------------------------------------------------------------
// FourierMellinEstimator

Warp make_similarity(double a, double b, double tx, double ty) {
  Warp w = Warp::identity(WarpModelKind::Similarity);
  w.params[0] = a;
  w.params[1] = b;
  w.params[2] = tx;
  w.params[3] = ty;
  w.H_cur_prev = cv::Matx33d(a, -b, tx, b, a, ty, 0, 0, 1);
  return w;
}

struct FourierMellinEstimator::Impl {
  FourierMellinConfig config;

  // Geometry of the current buffers.
  cv::Size full{0, 0}, work{0, 0};
  int square = 0;  // side of the centred square used for rotation and scale
  cv::Rect inner;
  double klog = 1, kangle = 1;

  // Working images (CV_32F at working resolution).
  cv::Mat small8, prev_w, cur_w;
  // Rotation-scale stage.
  std::unique_ptr<PhaseCorrelator> square_pc, polar_pc, shift_pc, patch_pc, final_pc;
  cv::Mat high_pass, spec_sq, mag_prev, mag_cur, map_x, map_y, polar_prev, polar_cur;
  cv::Mat spec_polar_prev, spec_polar_cur;
  // Translation stage.
  cv::Size coarse{0, 0};  // resolution of the translation stage
  cv::Mat prev_c, cur_c, warped_c, warped, spec_cur, spec_warped, spec_flipped;
  // Refinement.
  int patch = 0;
  cv::Mat patch_a, patch_b, spec_pa, spec_pb;
  std::vector<cv::Point2d> ref_p, ref_q;
  std::vector<double> ref_w, residuals, sorted;

  void prepare(cv::Size size);
  void to_work(const cv::Mat& gray, cv::Mat& out);
  void magnitude(const cv::Mat& work_img, cv::Mat& mag);
  EgoMotion run(const Frame& prev, const Frame& cur);
  bool refine(cv::Matx33d& H, double& rms, int& used);
  double score(const cv::Matx33d& H) const;

  std::vector<PhasePeak> rs_peaks, t_peaks;
  cv::Mat prev_blur, cur_blur;
};

// How much of the frame a candidate aligns: the number of points of a 4-pixel grid of cur
// whose (blurred) grey level differs from prev's at the mapped place by less than 8 levels.
// Cheap (about 5000 bilinear samples) and, unlike peak height, favours the background over
// a large moving object.
double FourierMellinEstimator::Impl::score(const cv::Matx33d& H) const {
  const cv::Matx33d Hi = H.inv();
  const int w = work.width, h = work.height;
  int inliers = 0;
  for (int y = 2; y < h - 2; y += 4) {
    const auto* c = cur_blur.ptr<float>(y);
    for (int x = 2; x < w - 2; x += 4) {
      const double px = Hi(0, 0) * x + Hi(0, 1) * y + Hi(0, 2), py = Hi(1, 0) * x + Hi(1, 1) * y + Hi(1, 2);
      if (px < 0 || py < 0 || px >= w - 1 || py >= h - 1) continue;
      const int ix = static_cast<int>(px), iy = static_cast<int>(py);
      const float fx = static_cast<float>(px - ix), fy = static_cast<float>(py - iy);
      const float* r0 = prev_blur.ptr<float>(iy) + ix;
      const float* r1 = prev_blur.ptr<float>(iy + 1) + ix;
      const float v = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
      inliers += std::abs(v - c[x]) < 8.0f ? 1 : 0;
    }
  }
  return inliers;
}

void FourierMellinEstimator::Impl::prepare(cv::Size size) {
  if (size == full) return;
  full = size;
  int factor = 1;
  if (config.max_work_width > 0 && size.width > config.max_work_width) {
    factor = (size.width + config.max_work_width - 1) / config.max_work_width;
  }
  work = {std::max(32, (size.width + factor / 2) / factor), std::max(32, (size.height + factor / 2) / factor)};
  prev_w.create(work, CV_32F);
  cur_w.create(work, CV_32F);

  // The spectrum of a non-square image has different frequency steps in x and y, which
  // would turn a rotation into a shear: rotation and scale come from a centred square.
  square = cv::getOptimalDFTSize(std::min(work.width, work.height));
  if (square > std::min(work.width, work.height)) square = std::min(work.width, work.height) & ~1;
  square_pc = std::make_unique<PhaseCorrelator>(cv::Size(square, square), PhaseCorrelator::Window::Radial);
  const int x0 = (work.width - square) / 2, y0 = (work.height - square) / 2;
  inner = cv::Rect(x0, y0, square, square);
  high_pass.create(square, square, CV_32F);
  for (int y = 0; y < square; ++y) {
    auto* row = high_pass.ptr<float>(y);
    const double eta = (y - square / 2) / static_cast<double>(square);
    for (int x = 0; x < square; ++x) {
      const double xi = (x - square / 2) / static_cast<double>(square);
      // Reddy & Chatterji's emphasis H = (1 - X)(2 - X), X = cos(pi xi) cos(pi eta): zero at
      // DC, largest at the Nyquist corners; it removes the false peak at 0 degrees that the
      // strong low frequencies (and the window) cause (Thoduka et al., "High-pass Filtering").
      const double X = std::cos(kPi * xi) * std::cos(kPi * eta);
      row[x] = static_cast<float>(std::pow((1.0 - X) * (2.0 - X), config.high_pass));
    }
  }
  mag_prev.create(square, square, CV_32F);
  mag_cur.create(square, square, CV_32F);

  // Log-polar resampling of the centred magnitudes over radii [r_min, r_max]. This is
  // cv::warpPolar's WARP_POLAR_LOG mapping (angle along rows, log-radius along columns) with
  // one change measured to matter: warpPolar starts at radius 1, and the first columns then
  // resample the few pixels next to DC, a pattern that repeats every 90 degrees in both
  // spectra and made false rotation peaks at +-90 degrees (test: -5 deg and 3 deg steps).
  // The maps are built once and cv::remap reuses them (warpPolar rebuilds them per call).
  // Angles cover [0, pi) only: |F| repeats after pi, and a full turn would give every peak a
  // twin at +pi (wasting the candidates) and halve the angular resolution.
  const int n = config.log_polar_size;
  const double r_max = square / 2.0 - 1.0, r_min = std::max(2.0, square / 60.0);
  const double cx = square / 2, cy = square / 2;
  map_x.create(n, n, CV_32F);
  map_y.create(n, n, CV_32F);
  for (int i = 0; i < n; ++i) {
    const double phi = kPi * i / n;
    for (int j = 0; j < n; ++j) {
      const double r = r_min * std::pow(r_max / r_min, j / static_cast<double>(n));
      map_x.at<float>(i, j) = static_cast<float>(cx + r * std::cos(phi));
      map_y.at<float>(i, j) = static_cast<float>(cy + r * std::sin(phi));
    }
  }
  klog = n / std::log(r_max / r_min);
  kangle = n / kPi;
  polar_prev.create(n, n, CV_32F);
  polar_cur.create(n, n, CV_32F);
  // The angle axis (rows) is periodic, so only the log-radius axis is windowed.
  // Full whitening (classic phase correlation) lets the resampling lattice of remap, a faint
  // pattern at the same place in both log-polar images, outvote the content: measured here,
  // 5 of 10 test steps locked onto 0 or +-90 degrees with exponent 1, none with 0.5.
  polar_pc = std::make_unique<PhaseCorrelator>(cv::Size(n, n), PhaseCorrelator::Window::HannColumns,
                                               config.polar_whitening);

  coarse = work;
  if (config.refine_passes > 0 && work.width >= 128 && work.height >= 128) coarse = {work.width / 2, work.height / 2};
  shift_pc = std::make_unique<PhaseCorrelator>(coarse);
  warped.create(work, CV_32F);
  warped_c.create(coarse, CV_32F);
  if (coarse != work) {
    final_pc = std::make_unique<PhaseCorrelator>(work);
    prev_c.create(coarse, CV_32F);
    cur_c.create(coarse, CV_32F);
  }

  const int g = config.refine_grid;
  const int side = std::min(work.width, work.height) * 2 / (g + 1);
  patch = 16;
  while (patch * 2 <= side) patch *= 2;
  patch_pc = std::make_unique<PhaseCorrelator>(cv::Size(patch, patch));
  patch_a.create(patch, patch, CV_32F);
  patch_b.create(patch, patch, CV_32F);
  ref_p.reserve(static_cast<size_t>(g * g));
  ref_q.reserve(static_cast<size_t>(g * g));
  ref_w.reserve(static_cast<size_t>(g * g));
  residuals.reserve(static_cast<size_t>(g * g));
  sorted.reserve(static_cast<size_t>(g * g));
  rs_peaks.resize(static_cast<size_t>(config.candidates));
  t_peaks.resize(static_cast<size_t>(config.candidates));
  prev_blur.create(work, CV_32F);
  cur_blur.create(work, CV_32F);
}

void FourierMellinEstimator::Impl::to_work(const cv::Mat& gray, cv::Mat& out) {
  if (work == full) {
    gray.convertTo(out, CV_32F);
  } else {
    cv::resize(gray, small8, work, 0, 0, cv::INTER_AREA);
    small8.convertTo(out, CV_32F);
  }
}

void FourierMellinEstimator::Impl::magnitude(const cv::Mat& work_img, cv::Mat& mag) {
  square_pc->spectrum(work_img(inner), spec_sq);
  // |F| with the quadrants swapped (DC to the centre) and the high-pass emphasis applied.
  const int half = square / 2;
  for (int y = 0; y < square; ++y) {
    const auto* s = spec_sq.ptr<cv::Vec2f>(y);
    auto* m = mag.ptr<float>((y + half) % square);
    const auto* hp = high_pass.ptr<float>((y + half) % square);
    for (int x = 0; x < square; ++x) {
      const int xs = (x + half) % square;
      m[xs] = std::sqrt(s[x][0] * s[x][0] + s[x][1] * s[x][1]) * hp[xs];
    }
  }
}

bool FourierMellinEstimator::Impl::refine(cv::Matx33d& H, double& rms, int& used) {
  cv::warpAffine(prev_w, warped, affine_part(H), work, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
  const int g = config.refine_grid;
  ref_p.clear();
  ref_q.clear();
  ref_w.clear();
  for (int j = 0; j < g; ++j) {
    for (int i = 0; i < g; ++i) {
      const int x0 = (work.width - patch) * i / (g - 1);
      const int y0 = (work.height - patch) * j / (g - 1);
      const cv::Rect r(x0, y0, patch, patch);
      patch_pc->spectrum(warped(r), spec_pa);
      patch_pc->spectrum(cur_w(r), spec_pb);
      const PhasePeak pk = patch_pc->correlate(spec_pa, spec_pb);
      if (pk.response < config.min_peak) continue;
      const cv::Point2d c(x0 + (patch - 1) / 2.0, y0 + (patch - 1) / 2.0);
      ref_p.push_back(c);
      ref_q.push_back(c + pk.shift);
      ref_w.push_back(pk.response);
    }
  }
  // Robust fit: patches on independently moving things disagree with the rest; drop those
  // whose residual exceeds 3 robust sigmas (at least 0.5 px) and refit.
  cv::Matx33d R;
  for (int pass = 0; pass < 3; ++pass) {
    int n = 0;
    for (double w : ref_w) n += w > 0 ? 1 : 0;
    if (n < 3 || !fit_similarity(ref_p, ref_q, ref_w, R)) return false;
    residuals.clear();
    for (size_t k = 0; k < ref_p.size(); ++k) {
      if (ref_w[k] <= 0) continue;
      const cv::Point3d m = R * cv::Point3d(ref_p[k].x, ref_p[k].y, 1.0);
      residuals.push_back(cv::norm(cv::Point2d(m.x, m.y) - ref_q[k]));
    }
    sorted.assign(residuals.begin(), residuals.end());
    const double limit = std::max(0.5, 3.0 * 1.4826 * upper_median(sorted));
    bool changed = false;
    double ss = 0;
    used = 0;
    for (size_t k = 0; k < ref_p.size(); ++k) {
      if (ref_w[k] <= 0) continue;
      const cv::Point3d m = R * cv::Point3d(ref_p[k].x, ref_p[k].y, 1.0);
      const double e = cv::norm(cv::Point2d(m.x, m.y) - ref_q[k]);
      if (e > limit) {
        ref_w[k] = 0;
        changed = true;
      } else {
        ss += e * e;
        ++used;
      }
    }
    rms = used > 0 ? std::sqrt(ss / used) : 0.0;
    if (!changed) break;
  }
  H = R * H;
  return true;
}

EgoMotion FourierMellinEstimator::Impl::run(const Frame& prev, const Frame& cur) {
  EgoMotion em;
  em.estimator = "fourier-mellin";
  em.warp = Warp::identity(WarpModelKind::Similarity);
  if (prev.gray.size() != cur.gray.size() || prev.gray.type() != CV_8UC1 || cur.gray.type() != CV_8UC1) {
    throw InputError(fmt::format("fourier-mellin: frames {} ({}x{}) and {} ({}x{}) must be 8-bit grey of one size",
                                 prev.index, prev.gray.cols, prev.gray.rows, cur.index, cur.gray.cols, cur.gray.rows));
  }
  if (prev.gray.cols < 32 || prev.gray.rows < 32) {
    throw InputError(fmt::format("fourier-mellin: frame {} is {}x{}, need at least 32x32", cur.index,
                                 cur.gray.cols, cur.gray.rows));
  }
  prepare(prev.gray.size());
  to_work(prev.gray, prev_w);
  to_work(cur.gray, cur_w);

  cv::Scalar mean, stddev_prev, stddev_cur;
  cv::meanStdDev(prev_w, mean, stddev_prev);
  cv::meanStdDev(cur_w, mean, stddev_cur);
  const double texture = std::min(stddev_prev[0], stddev_cur[0]);
  if (texture < config.min_texture) {
    em.message = fmt::format("uniform frame: grey standard deviation {:.2f} below fourier_mellin.min_texture {}",
                             texture, config.min_texture);
    return em;
  }

  // 1. Rotation and scale: phase correlation of the log-polar magnitude spectra.
  magnitude(prev_w, mag_prev);
  magnitude(cur_w, mag_cur);
  cv::remap(mag_prev, polar_prev, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::remap(mag_cur, polar_cur, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  polar_pc->spectrum(polar_prev, spec_polar_prev);
  polar_pc->spectrum(polar_cur, spec_polar_cur);
  const int n_rs = polar_pc->correlate_peaks(spec_polar_prev, spec_polar_cur,
                                             std::span<PhasePeak>(rs_peaks.data(), static_cast<size_t>(config.candidates)));

  // 2. Translation: phase correlation of the de-rotated, de-scaled prev with cur, for each
  // rotation-scale peak, for theta and theta + pi, for the strongest translation peaks.
  // A large moving object makes its own peaks; the candidates are told apart by how much of
  // the frame they align (score()), not by peak height alone.
  // With refinement to restore sub-pixel accuracy, this stage runs at half the working
  // resolution: its 7 transforms were the largest cost (see docs/fourier_mellin.md).
  if (coarse != work) {
    cv::resize(prev_w, prev_c, coarse, 0, 0, cv::INTER_AREA);
    cv::resize(cur_w, cur_c, coarse, 0, 0, cv::INTER_AREA);
  } else {
    prev_c = prev_w;
    cur_c = cur_w;
  }
  const double cfx = coarse.width / static_cast<double>(work.width);
  const double cfy = coarse.height / static_cast<double>(work.height);
  const cv::Matx33d S_cw(cfx, 0, 0.5 * cfx - 0.5, 0, cfy, 0.5 * cfy - 0.5, 0, 0, 1);  // work -> coarse
  const cv::Matx33d S_wc = S_cw.inv();
  const cv::Point2d centre((coarse.width - 1) / 2.0, (coarse.height - 1) / 2.0);
  const cv::Matx33d F(-1, 0, 2 * centre.x, 0, -1, 2 * centre.y, 0, 0, 1);
  shift_pc->spectrum(cur_c, spec_cur);
  const bool choose = n_rs > 1 || config.resolve_180 || config.candidates > 1;
  if (choose) {
    cv::GaussianBlur(prev_w, prev_blur, cv::Size(5, 5), 1.5);
    cv::GaussianBlur(cur_w, cur_blur, cv::Size(5, 5), 1.5);
  }
  cv::Matx33d H = cv::Matx33d::eye();
  double best_score = -1;
  PhasePeak best, best_rs;
  const int n_t = std::min(config.candidates, 2);
  for (int r = 0; r < n_rs; ++r) {
    // The spectrum of cur is that of prev rotated by +theta and scaled by 1/s.
    double theta = rs_peaks[static_cast<size_t>(r)].shift.y / kangle;
    const double scale = std::exp(-rs_peaks[static_cast<size_t>(r)].shift.x / klog);
    // |F| is symmetric under 180 degrees: theta is known modulo pi here.
    if (theta > kPi / 2) theta -= kPi;
    if (theta <= -kPi / 2) theta += kPi;
    const cv::Matx33d W1 = similarity_about(scale, theta, centre);
    cv::warpAffine(prev_c, warped_c, affine_part(W1), coarse, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
    for (int flip = 0; flip < (config.resolve_180 ? 2 : 1); ++flip) {
      if (flip == 0) {
        shift_pc->spectrum(warped_c, spec_warped);
      } else {
        // theta + pi is the de-rotated frame turned by 180 degrees about the centre: a flip,
        // whose spectrum follows from the one just computed (no interpolation, no transform).
        shift_pc->flipped_spectrum(spec_warped, spec_flipped);
        spec_flipped.copyTo(spec_warped);
      }
      const int found = shift_pc->correlate_peaks(spec_warped, spec_cur,
                                                  std::span<PhasePeak>(t_peaks.data(), static_cast<size_t>(n_t)));
      for (int k = 0; k < found; ++k) {
        const PhasePeak& pk = t_peaks[static_cast<size_t>(k)];
        const cv::Matx33d Hc = S_wc * (flip ? translation(pk.shift) * F * W1 : translation(pk.shift) * W1) * S_cw;
        const double sc = choose ? score(Hc) : pk.response;
        if (sc > best_score) {
          best_score = sc;
          best = pk;
          best_rs = rs_peaks[static_cast<size_t>(r)];
          H = Hc;
        }
      }
    }
  }
  em.confidence = best.response;
  // Peak mass alone does not tell a match from chance: two unrelated noise frames reach
  // min_peak on a 160x120 surface. The chosen candidate's peaks must also stand out of their
  // surface's noise floor (PhasePeak::significance). Measured (docs/fourier_mellin.md): on
  // pairs of unrelated noise frames from 64x48 to 640x480 the rotation-scale peak stays at
  // 3.0-4.1 deviations (its surface, under partial whitening, is smooth) and the translation
  // peak, the best of up to 8 candidates, reaches 6.5; on real and generated pairs the
  // rotation-scale peak is at least 6.3 and the translation peak 6.6.
  if (const double weakest = std::min(best_rs.significance, best.significance); weakest < config.min_significance) {
    em.message = fmt::format("no phase-correlation peak stands out of the noise: rotation-scale {:.1f}, translation "
                             "{:.1f} standard deviations, below fourier_mellin.min_significance {}",
                             best_rs.significance, best.significance, config.min_significance);
    return em;
  }
  if (best.response < config.min_peak) {
    em.message = fmt::format("weak phase-correlation peak {:.3f} below fourier_mellin.min_peak {}", best.response,
                             config.min_peak);
    return em;
  }

  // 3. Refinement from patch shifts (sub-pixel accuracy over the whole frame).
  for (int pass = 0; pass < config.refine_passes; ++pass) {
    double rms = 0;
    int used = 0;
    if (!refine(H, rms, used)) break;
    em.inliers = used;
    em.matches = config.refine_grid * config.refine_grid;
    em.rms = rms;
  }
  if (coarse != work) {
    // The peak strength of the registered pair at working resolution is the confidence: at
    // half resolution two unrelated noise images still reach 0.05 (UnrelatedFramesHaveWeakPeak).
    cv::warpAffine(prev_w, warped, affine_part(H), work, cv::INTER_LINEAR, cv::BORDER_REFLECT101);
    const PhasePeak final_peak = final_pc->correlate_images(warped, cur_w);
      em.confidence = final_peak.response;
    if (final_peak.response < config.min_peak || final_peak.significance < config.min_significance) {
      em.message = fmt::format("weak phase-correlation peak {:.3f} ({:.1f} standard deviations) below "
                               "fourier_mellin.min_peak {} or min_significance {}",
                               final_peak.response, final_peak.significance, config.min_peak, config.min_significance);
      em.inliers = em.matches = 0;
      em.rms = 0;
      return em;
    }
  }

  // Back to full-resolution pixel coordinates: x_work = (x + 0.5) * f - 0.5 per axis.
  if (work != full) {
    const double fx = work.width / static_cast<double>(full.width), fy = work.height / static_cast<double>(full.height);
    const cv::Matx33d S(fx, 0, 0.5 * fx - 0.5, 0, fy, 0.5 * fy - 0.5, 0, 0, 1);
    H = S.inv() * H * S;
    em.rms /= 0.5 * (fx + fy);
  }
  // Project onto a similarity (exact unless the working copy was scaled anisotropically).
  const double a = 0.5 * (H(0, 0) + H(1, 1)), b = 0.5 * (H(1, 0) - H(0, 1));
  em.warp = make_similarity(a, b, H(0, 2), H(1, 2));
  em.ok = true;
  return em;
}

FourierMellinEstimator::FourierMellinEstimator(const FourierMellinConfig& config) : impl_(std::make_unique<Impl>()) {
  EstimatorConfig full;
  full.kind = EstimatorKind::FourierMellin;
  full.model = WarpModelKind::Similarity;
  full.fourier_mellin = config;
  validate(full);
  impl_->config = config;
}

FourierMellinEstimator::~FourierMellinEstimator() = default;

const FourierMellinConfig& FourierMellinEstimator::config() const { return impl_->config; }

EgoMotion FourierMellinEstimator::estimate(const Frame& prev, const Frame& cur) { return impl_->run(prev, cur); }

std::unique_ptr<EgoMotionEstimator> make_fourier_mellin_estimator(const EstimatorConfig& config) {
  validate(config);
  return std::make_unique<FourierMellinEstimator>(config.fourier_mellin);
}

}  // namespace egotrack
