// Fourier-Mellin estimator: accuracy against known similarity warps of a textured image,
// the 180-degree ambiguity, downscaled work, and low confidence where registration is
// impossible.
#include <cmath>
#include <numbers>
#include <algorithm>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/core/warp.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A natural-looking texture: noise at several scales plus random shapes (fixed seed).
cv::Mat make_texture(int side, unsigned seed) {
  cv::RNG rng(seed);
  cv::Mat acc = cv::Mat::zeros(side, side, CV_32F), noise(side, side, CV_32F), blurred;
  for (double sigma : {1.0, 3.0, 8.0, 20.0}) {
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, blurred, cv::Size(0, 0), sigma);
    cv::normalize(blurred, blurred, -1.0, 1.0, cv::NORM_MINMAX);
    acc += blurred;
  }
  cv::normalize(acc, acc, 40, 200, cv::NORM_MINMAX);
  cv::Mat img;
  acc.convertTo(img, CV_8U);
  for (int k = 0; k < 60; ++k) {
    const cv::Point c(rng.uniform(0, side), rng.uniform(0, side));
    const int r = rng.uniform(4, 30);
    const cv::Scalar v(rng.uniform(0, 256));
    if (k % 2 == 0) cv::circle(img, c, r, v, cv::FILLED, cv::LINE_AA);
    else cv::rectangle(img, cv::Rect(c.x, c.y, r, r * 2), v, cv::FILLED);
  }
  return img;
}

// The similarity M (prev -> cur) about the frame centre, as a 3x3 matrix.
cv::Matx33d similarity(double deg, double scale, double tx, double ty, cv::Size frame) {
  const double a = scale * std::cos(deg * kDeg), b = scale * std::sin(deg * kDeg);
  const double cx = (frame.width - 1) / 2.0, cy = (frame.height - 1) / 2.0;
  return {a, -b, cx - a * cx + b * cy + tx, b, a, cy - b * cx - a * cy + ty, 0, 0, 1};
}

Frame render(const cv::Mat& texture, const cv::Matx33d& G_canvas_frame, cv::Size frame, int index) {
  Frame f;
  f.index = index;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << G_canvas_frame(0, 0), G_canvas_frame(0, 1), G_canvas_frame(0, 2),
                     G_canvas_frame(1, 0), G_canvas_frame(1, 1), G_canvas_frame(1, 2));
  cv::warpAffine(texture, f.gray, M, frame, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT101);
  cv::cvtColor(f.gray, f.color, cv::COLOR_GRAY2BGR);
  return f;
}

// A pair (prev, cur) with cur = prev moved by M (H_cur_prev = M).
std::pair<Frame, Frame> make_pair(const cv::Mat& texture, const cv::Matx33d& M, cv::Size frame) {
  const cv::Matx33d G0(1, 0, (texture.cols - frame.width) / 2.0, 0, 1, (texture.rows - frame.height) / 2.0, 0, 0, 1);
  return {render(texture, G0, frame, 1), render(texture, G0 * M.inv(), frame, 2)};
}

// Mean distance between the estimated and the true warp over a 10x10 grid of the frame.
double grid_error(const Warp& w, const cv::Matx33d& M, cv::Size frame) {
  double sum = 0;
  int n = 0;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      const cv::Point2d p(i * (frame.width - 1) / 9.0, j * (frame.height - 1) / 9.0);
      const cv::Point3d t = M * cv::Point3d(p.x, p.y, 1);
      sum += cv::norm(w.map(p) - cv::Point2d(t.x, t.y));
      ++n;
    }
  return sum / n;
}

double rotation_deg(const Warp& w) { return std::atan2(w.params[1], w.params[0]) / kDeg; }

struct Case {
  double deg, scale, tx, ty;
};

class FourierMellinAccuracy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { texture_ = new cv::Mat(make_texture(900, 7)); }
  static void TearDownTestSuite() { delete texture_; }
  static cv::Mat* texture_;
};
cv::Mat* FourierMellinAccuracy::texture_ = nullptr;

TEST_F(FourierMellinAccuracy, SimilarityStepsAt320x240) {
  const cv::Size frame(320, 240);
  FourierMellinEstimator fm{FourierMellinConfig{}};
  const Case cases[] = {{0, 1, 13.3, -7.6},   {3, 1, 0, 0},      {-5, 1, 4.5, 2.5},    {0, 1.05, 0, 0},
                        {0, 0.95, -6, 3},     {4, 1.04, 15, -12}, {-2.5, 0.97, -20, 18}, {1.2, 1.02, 7.7, 19.1},
                        {-4.4, 1.03, -11, -9}, {5, 0.95, 20, 20}};
  double sum_grid = 0, sum_rot = 0;
  for (const auto& c : cases) {
    const auto M = similarity(c.deg, c.scale, c.tx, c.ty, frame);
    auto [prev, cur] = make_pair(*texture_, M, frame);
    const EgoMotion em = fm.estimate(prev, cur);
    ASSERT_TRUE(em.ok) << em.message;
    EXPECT_EQ(em.warp.model, WarpModelKind::Similarity);
    const double ge = grid_error(em.warp, M, frame);
    const double re = std::abs(rotation_deg(em.warp) - c.deg);
    const double se = std::abs(std::hypot(em.warp.params[0], em.warp.params[1]) - c.scale);
    sum_grid += ge;
    sum_rot += re;
    EXPECT_LT(ge, 0.5) << "deg " << c.deg << " scale " << c.scale << " t " << c.tx << "," << c.ty;
    EXPECT_LT(re, 0.2) << "deg " << c.deg;
    EXPECT_LT(se, 0.003) << "scale " << c.scale;
    // H_cur_prev agrees with the parameters.
    const cv::Point2d p(37, 201);
    const cv::Point3d h = em.warp.H_cur_prev * cv::Point3d(p.x, p.y, 1);
    EXPECT_NEAR(h.x, em.warp.map(p).x, 1e-9);
    EXPECT_NEAR(h.y, em.warp.map(p).y, 1e-9);
    std::printf("deg %5.1f scale %.2f t (%5.1f,%5.1f): grid %.3f px, rot %.3f deg, scale %.4f, conf %.3f\n", c.deg,
                c.scale, c.tx, c.ty, ge, re, se, em.confidence);
  }
  const double n = std::size(cases);
  std::printf("mean grid error %.3f px, mean rotation error %.3f deg\n", sum_grid / n, sum_rot / n);
  EXPECT_LE(sum_grid / n, 0.3);
  EXPECT_LE(sum_rot / n, 0.2);
}

TEST_F(FourierMellinAccuracy, WithoutRefinementStillCoarselyRight) {
  const cv::Size frame(320, 240);
  FourierMellinConfig cfg;
  cfg.refine_passes = 0;
  FourierMellinEstimator fm{cfg};
  const auto M = similarity(4, 1.04, 15, -12, frame);
  auto [prev, cur] = make_pair(*texture_, M, frame);
  const EgoMotion em = fm.estimate(prev, cur);
  ASSERT_TRUE(em.ok) << em.message;
  std::printf("unrefined: grid %.3f px rot err %.3f deg\n", grid_error(em.warp, M, frame),
              std::abs(rotation_deg(em.warp) - 4));
  EXPECT_LT(grid_error(em.warp, M, frame), 2.0);
}

TEST_F(FourierMellinAccuracy, Resolves180DegreeAmbiguity) {
  const cv::Size frame(320, 240);
  FourierMellinEstimator fm{FourierMellinConfig{}};
  for (double deg : {177.0, -176.0}) {
    const auto M = similarity(deg, 1.0, 5, -3, frame);
    auto [prev, cur] = make_pair(*texture_, M, frame);
    const EgoMotion em = fm.estimate(prev, cur);
    ASSERT_TRUE(em.ok) << em.message;
    double err = std::remainder(rotation_deg(em.warp) - deg, 360.0);
    EXPECT_LT(std::abs(err), 0.3) << "deg " << deg << " got " << rotation_deg(em.warp);
    EXPECT_LT(grid_error(em.warp, M, frame), 0.5);
  }
}

TEST_F(FourierMellinAccuracy, DownscaledWorkAt640x480) {
  const cv::Size frame(640, 480);
  FourierMellinEstimator fm{FourierMellinConfig{}};  // max_work_width 320: works at half size
  double sum = 0;
  const Case cases[] = {{3, 1.03, 25, -14}, {-4, 0.96, -30, 10}, {0, 1, 17.5, 33.2}};
  for (const auto& c : cases) {
    const auto M = similarity(c.deg, c.scale, c.tx, c.ty, frame);
    auto [prev, cur] = make_pair(*texture_, M, frame);
    const EgoMotion em = fm.estimate(prev, cur);
    ASSERT_TRUE(em.ok) << em.message;
    const double ge = grid_error(em.warp, M, frame);
    std::printf("640x480 deg %.1f: grid %.3f px rot err %.3f\n", c.deg, ge, std::abs(rotation_deg(em.warp) - c.deg));
    EXPECT_LT(std::abs(rotation_deg(em.warp) - c.deg), 0.2);
    sum += ge;
  }
  // Full-resolution pixels are twice the working ones.
  EXPECT_LT(sum / std::size(cases), 0.6);
}

// The generator's sequences (textured canvas, moving objects, sensor noise) with rotating,
// zooming and mixed similarity cameras at 320x240, scored against their exact ego truth.
TEST(FourierMellinSynthetic, RotateZoomMixedAt320x240) {
  for (CameraMotion motion : {CameraMotion::Rotate, CameraMotion::Zoom, CameraMotion::Mixed}) {
    SynthConfig sc;
    sc.frames = 16;
    sc.camera = motion;
    sc.seed = 4;
    const SynthSequence seq = generate_synthetic(sc);
    FourierMellinEstimator fm{FourierMellinConfig{}};
    double grid = 0, rot = 0, worst = 0;
    int n = 0;
    for (size_t i = 0; i + 1 < seq.frames.size(); ++i) {
      const EgoMotion em = fm.estimate(seq.frames[i], seq.frames[i + 1]);
      ASSERT_TRUE(em.ok) << to_string(motion) << " frame " << i + 2 << ": " << em.message;
      const Warp& truth = seq.ego_truth[i];
      const double ge = mean_grid_error(em.warp, truth, sc.size);
      const double re = std::abs(std::remainder(
          rotation_deg(em.warp) - std::atan2(truth.H_cur_prev(1, 0), truth.H_cur_prev(0, 0)) / kDeg, 360.0));
      grid += ge;
      rot += re;
      worst = std::max(worst, ge);
      ++n;
    }
    std::printf("synthetic %-6s: mean grid error %.3f px (worst %.3f), mean rotation error %.4f deg\n",
                std::string(to_string(motion)).c_str(), grid / n, worst, rot / n);
    EXPECT_LE(grid / n, 0.3) << to_string(motion);
    EXPECT_LE(rot / n, 0.2) << to_string(motion);
  }
}

// Real footage has no true warps; the reference is KLT with a forward-backward check and
// OpenCV's RANSAC similarity (estimateAffinePartial2D), the most accurate registration on real
// photos here. Consecutive frames, 320 px wide. FM must agree within 0.5 px on a pan with a
// small object (bear02) and a dancer (dance-twirl); car-shadow (a car filling the centre of
// the view) is printed, not asserted: there FM partly follows the car (docs/fourier_mellin.md).
TEST(FourierMellinReal, AgreesWithKltRansacOnConsecutiveFrames) {
  const auto root = test::shared_data_dir();
  if (root.empty()) GTEST_SKIP() << "no shared data";
  struct Seq {
    const char* folder;
    bool asserted;
  };
  for (const Seq& s : {Seq{"fbms-bear02", true}, Seq{"davis/dance-twirl/JPEGImages", true},
                       Seq{"davis/car-shadow/JPEGImages", false}}) {
    std::vector<std::filesystem::path> files;
    if (!std::filesystem::is_directory(root / s.folder)) continue;
    for (const auto& e : std::filesystem::directory_iterator(root / s.folder))
      if (e.path().extension() == ".jpg") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    auto load = [](const std::filesystem::path& p) {
      Frame f;
      const cv::Mat c = cv::imread(p.string());
      cv::resize(c, f.color, cv::Size(), 320.0 / c.cols, 320.0 / c.cols, cv::INTER_AREA);
      cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
      return f;
    };
    FourierMellinEstimator fm{FourierMellinConfig{}};
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i + 1 < files.size() && n < 15; ++i) {
      const Frame a = load(files[i]), b = load(files[i + 1]);
      std::vector<cv::Point2f> p, q, back, P, Q;
      std::vector<uchar> st, st2;
      std::vector<float> err;
      cv::goodFeaturesToTrack(a.gray, p, 500, 0.01, 6);
      cv::calcOpticalFlowPyrLK(a.gray, b.gray, p, q, st, err, cv::Size(21, 21), 4);
      cv::calcOpticalFlowPyrLK(b.gray, a.gray, q, back, st2, err, cv::Size(21, 21), 4);
      for (size_t k = 0; k < p.size(); ++k)
        if (st[k] && st2[k] && cv::norm(back[k] - p[k]) < 0.5) {
          P.push_back(p[k]);
          Q.push_back(q[k]);
        }
      if (P.size() < 20) continue;
      const cv::Mat M = cv::estimateAffinePartial2D(P, Q, cv::noArray(), cv::RANSAC, 1.0, 5000);
      if (M.empty()) continue;
      const Warp ref = make_similarity(M.at<double>(0, 0), M.at<double>(1, 0), M.at<double>(0, 2), M.at<double>(1, 2));
      const EgoMotion em = fm.estimate(a, b);
      ASSERT_TRUE(em.ok) << s.folder << " " << files[i] << ": " << em.message;
      sum += mean_grid_error(em.warp, ref, a.gray.size());
      ++n;
    }
    ASSERT_GT(n, 5) << s.folder;
    std::printf("%-30s %2d pairs: mean |FM - KLT/RANSAC| %.3f px\n", s.folder, n, sum / n);
    if (s.asserted) {
      EXPECT_LT(sum / n, 0.5) << s.folder;
    }
  }
}

TEST(FourierMellin, IdentityForIdenticalFrames) {
  const cv::Mat tex = make_texture(400, 3);
  Frame f;
  f.gray = tex(cv::Rect(20, 30, 320, 240)).clone();
  FourierMellinEstimator fm{FourierMellinConfig{}};
  const EgoMotion em = fm.estimate(f, f);
  ASSERT_TRUE(em.ok) << em.message;
  EXPECT_NEAR(em.warp.params[0], 1.0, 1e-3);
  EXPECT_NEAR(em.warp.params[1], 0.0, 1e-3);
  EXPECT_NEAR(em.warp.params[2], 0.0, 0.05);
  EXPECT_NEAR(em.warp.params[3], 0.0, 0.05);
  EXPECT_GT(em.confidence, 0.5);
}

TEST(FourierMellin, UniformFrameIsNotOk) {
  Frame a, b;
  a.gray = cv::Mat(240, 320, CV_8U, cv::Scalar(128));
  b.gray = cv::Mat(240, 320, CV_8U, cv::Scalar(128));
  FourierMellinEstimator fm{FourierMellinConfig{}};
  const EgoMotion em = fm.estimate(a, b);
  EXPECT_FALSE(em.ok);
  EXPECT_FALSE(em.message.empty());
  EXPECT_EQ(em.warp.params[0], 1.0);
  EXPECT_EQ(em.warp.params[2], 0.0);
  EXPECT_EQ(em.estimator, "fourier-mellin");
}

TEST(FourierMellin, UnrelatedFramesHaveWeakPeak) {
  // Independent noise images share nothing: the estimate must be refused. (Their peak mass
  // can exceed min_peak, 0.07 here: the refusal comes from the peaks' significance.)
  cv::RNG rng(11);
  Frame a, b;
  a.gray.create(240, 320, CV_8U);
  b.gray.create(240, 320, CV_8U);
  rng.fill(a.gray, cv::RNG::UNIFORM, 0, 256);
  rng.fill(b.gray, cv::RNG::UNIFORM, 0, 256);
  FourierMellinEstimator fm{FourierMellinConfig{}};
  const EgoMotion em = fm.estimate(a, b);
  EXPECT_FALSE(em.ok);
  EXPECT_NE(em.message.find("peak"), std::string::npos) << em.message;
}

TEST(FourierMellin, UnrelatedNoiseIsNotOkAtAnySize) {
  // Issue 18: on 160x120 noise the peak mass reached min_peak by chance and most pairs were
  // ok. The significance test (peaks above the surface's noise floor) holds at every working
  // size: full resolution, the half-resolution translation stage, the downscaled copy.
  cv::RNG rng(18);
  for (const cv::Size size : {cv::Size(64, 48), cv::Size(160, 120), cv::Size(320, 240), cv::Size(640, 480)}) {
    FourierMellinEstimator fm{FourierMellinConfig{}};
    Frame a, b;
    a.gray.create(size, CV_8U);
    rng.fill(a.gray, cv::RNG::UNIFORM, 0, 256);
    for (int i = 0; i < 6; ++i) {
      b.gray.create(size, CV_8U);
      rng.fill(b.gray, cv::RNG::UNIFORM, 0, 256);
      const EgoMotion em = fm.estimate(a, b);
      EXPECT_FALSE(em.ok) << size << " pair " << i << ": confidence " << em.confidence;
      std::swap(a, b);
    }
  }
}

TEST(FourierMellin, PeakSignificanceSeparatesShiftsFromNoise) {
  cv::RNG rng(5);
  cv::Mat a(120, 160, CV_32F), noise(120, 160, CV_32F);
  rng.fill(a, cv::RNG::UNIFORM, 0, 255);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat shifted;
  const cv::Matx23d t(1, 0, 3.4, 0, 1, -2.2);
  cv::warpAffine(a, shifted, t, a.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT101);
  PhaseCorrelator pc(a.size());
  const PhasePeak match = pc.correlate_images(a, shifted);
  const PhasePeak chance = pc.correlate_images(a, noise);
  // Gaussian noise over 19200 values rarely exceeds sqrt(2 ln 19200) = 4.4 deviations.
  EXPECT_LT(chance.significance, 6.0);
  EXPECT_GT(match.significance, 20.0);
}

TEST(FourierMellin, PhaseCorrelatorFindsIntegerAndSubpixelShifts) {
  const cv::Mat tex = make_texture(300, 5);
  cv::Mat a, b;
  tex(cv::Rect(40, 40, 128, 128)).convertTo(a, CV_32F);
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 3.25, 0, 1, -5.5);
  cv::Mat big, moved;
  tex.convertTo(big, CV_32F);
  cv::warpAffine(big, moved, shift, big.size(), cv::INTER_CUBIC);
  b = moved(cv::Rect(40, 40, 128, 128)).clone();
  PhaseCorrelator pc(a.size());
  const PhasePeak p = pc.correlate_images(a, b);
  EXPECT_NEAR(p.shift.x, 3.25, 0.15);
  EXPECT_NEAR(p.shift.y, -5.5, 0.15);
  EXPECT_GT(p.response, 0.2);
}

TEST(FourierMellin, PhaseCorrelatorSubpixelErrorIsSmall) {
  // Exact sub-pixel shifts: shift a 4x larger texture by whole pixels and shrink both by 4
  // with area averaging (interpolating a shift would itself be inexact near Nyquist). The
  // mean error of the sub-pixel peak on the refinement and translation sizes must stay
  // below 0.1 px.
  const cv::Mat tex = make_texture(1200, 9);
  cv::RNG rng(3);
  for (int side : {64, 128}) {
    PhaseCorrelator pc(cv::Size(side, side));
    double sum = 0;
    const int n = 30;
    for (int k = 0; k < n; ++k) {
      const int qx = rng.uniform(-24, 25), qy = rng.uniform(-24, 25);
      const int x0 = rng.uniform(100, 1200 - 4 * side - 100), y0 = rng.uniform(100, 1200 - 4 * side - 100);
      cv::Mat a8, b8, a, b;
      cv::resize(tex(cv::Rect(x0, y0, 4 * side, 4 * side)), a8, cv::Size(side, side), 0, 0, cv::INTER_AREA);
      // b(x) = a(x - d): b's window starts d earlier in the texture.
      cv::resize(tex(cv::Rect(x0 - qx, y0 - qy, 4 * side, 4 * side)), b8, cv::Size(side, side), 0, 0, cv::INTER_AREA);
      a8.convertTo(a, CV_32F);
      b8.convertTo(b, CV_32F);
      const PhasePeak p = pc.correlate_images(a, b);
      sum += std::hypot(p.shift.x - qx / 4.0, p.shift.y - qy / 4.0);
    }
    std::printf("side %d: mean sub-pixel error %.4f px\n", side, sum / n);
    EXPECT_LT(sum / n, 0.1) << side;
  }
}

TEST(FourierMellin, FlippedSpectrumEqualsSpectrumOfFlippedImage) {
  const cv::Mat tex = make_texture(300, 4);
  cv::Mat a, flipped;
  tex(cv::Rect(10, 20, 120, 90)).convertTo(a, CV_32F);
  cv::flip(a, flipped, -1);
  PhaseCorrelator pc(a.size());
  cv::Mat sa, sf, expected;
  pc.spectrum(a, sa);
  pc.flipped_spectrum(sa, sf);
  pc.spectrum(flipped, expected);
  EXPECT_LT(cv::norm(sf, expected, cv::NORM_INF), 1e-3 * cv::norm(expected, cv::NORM_INF));
}

TEST(FourierMellin, RejectsBadConfigAndInput) {
  FourierMellinConfig bad;
  bad.log_polar_size = 8;
  EXPECT_THROW(FourierMellinEstimator{bad}, ConfigError);
  FourierMellinEstimator fm{FourierMellinConfig{}};
  Frame a, b;
  a.gray = cv::Mat(240, 320, CV_8U, cv::Scalar(1));
  b.gray = cv::Mat(120, 160, CV_8U, cv::Scalar(1));
  EXPECT_THROW((void)fm.estimate(a, b), InputError);
  EstimatorConfig ec;
  ec.kind = EstimatorKind::FourierMellin;
  auto est = make_fourier_mellin_estimator(ec);
  EXPECT_EQ(est->name(), "fourier-mellin");
}

}  // namespace
}  // namespace egotrack
