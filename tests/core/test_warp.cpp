// Property suite of the linear warp models (one typed suite over all four), plus the
// homography dispatcher, make_warp, inverse_map and the grid error metric.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/warp.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

// Per-parameter role of each model: 0 = linear coefficient (identity 1 or 0), 1 =
// translation, 2 = quadratic coefficient. Used to draw realistic random warps.
template <class M> std::array<int, M::num_params> roles();
template <> std::array<int, 4> roles<SimilarityModel>() { return {0, 0, 1, 1}; }
template <> std::array<int, 6> roles<AffineModel>() { return {0, 0, 1, 0, 0, 1}; }
template <> std::array<int, 8> roles<BilinearModel>() { return {0, 0, 1, 2, 0, 0, 1, 2}; }
template <> std::array<int, 10> roles<PseudoPerspectiveModel>() { return {0, 0, 1, 2, 2, 0, 0, 1, 2, 2}; }

// Random params that are dyadic rationals (k / 2^e): with integer points the warped points
// are then exactly representable as float, so "noise-free" really is noise-free.
template <class M>
std::array<double, M::num_params> random_dyadic_params(std::mt19937& rng) {
  std::uniform_int_distribution<int> k(-3, 3);
  auto a = M::identity();
  const auto r = roles<M>();
  for (int i = 0; i < M::num_params; ++i) {
    if (r[i] == 0) a[i] += k(rng) / 128.0;    // up to 2.3 % scale / rotation / shear
    if (r[i] == 1) a[i] += k(rng) * 2.5;      // up to 7.5 px
    if (r[i] == 2) a[i] += k(rng) / 16384.0;  // up to ~19 px at the far corner
  }
  return a;
}

const cv::Size kFrame(320, 240);

template <class M>
Warp warp_of(const std::array<double, M::num_params>& a) {
  return make_warp(M::kind, a, kFrame);
}

struct PointSet {
  std::vector<cv::Point2f> prev, cur;
};

template <class M>
PointSet integer_points(const Warp& w, std::mt19937& rng, int n) {
  std::uniform_int_distribution<int> ux(0, kFrame.width - 1), uy(0, kFrame.height - 1);
  PointSet s;
  for (int i = 0; i < n; ++i) {
    const cv::Point2f p(static_cast<float>(ux(rng)), static_cast<float>(uy(rng)));
    s.prev.push_back(p);
    s.cur.emplace_back(w.map(p));
  }
  return s;
}

}  // namespace

template <class M>
class LinearModel : public ::testing::Test {};
using Models = ::testing::Types<SimilarityModel, AffineModel, BilinearModel, PseudoPerspectiveModel>;
TYPED_TEST_SUITE(LinearModel, Models);

TYPED_TEST(LinearModel, RecoversExactParamsFromNoiseFreeCorrespondences) {
  using M = TypeParam;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const auto a = random_dyadic_params<M>(rng);
    const Warp truth = warp_of<M>(a);
    const PointSet s = integer_points<M>(truth, rng, 100);
    for (std::size_t i = 0; i < s.prev.size(); ++i) {
      // The construction really is exact (see random_dyadic_params).
      ASSERT_EQ(double(s.cur[i].x), truth.map(s.prev[i]).x);
    }
    const auto fit = fit_least_squares<M>(s.prev, s.cur);
    ASSERT_TRUE(fit.has_value());
    EXPECT_EQ(fit->model, M::kind);
    EXPECT_LT(mean_grid_error(*fit, truth, kFrame), 1e-6) << "trial " << trial;
    for (int i = 0; i < M::num_params; ++i) EXPECT_NEAR(fit->params[i], a[i], 1e-7 * (1 + std::abs(a[i])));
  }
}

TYPED_TEST(LinearModel, StaysAccurateUnderHalfPixelNoise) {
  using M = TypeParam;
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.5);
  double worst = 0, sum = 0;
  const int trials = 20;
  for (int trial = 0; trial < trials; ++trial) {
    const Warp truth = warp_of<M>(random_dyadic_params<M>(rng));
    PointSet s = integer_points<M>(truth, rng, 300);
    for (auto& q : s.cur) q += cv::Point2f(static_cast<float>(noise(rng)), static_cast<float>(noise(rng)));
    const auto fit = fit_least_squares<M>(s.prev, s.cur);
    ASSERT_TRUE(fit.has_value());
    const double e = mean_grid_error(*fit, truth, kFrame);
    worst = std::max(worst, e);
    sum += e;
  }
  // Least squares averages the noise: expected error ~ 0.5 * sqrt(P / N) ~ 0.05-0.1 px.
  EXPECT_LT(sum / trials, 0.15);
  EXPECT_LT(worst, 0.3);
}

TYPED_TEST(LinearModel, IdentityRoundTrip) {
  using M = TypeParam;
  std::mt19937 rng(13);
  const Warp id = Warp::identity(M::kind);
  EXPECT_EQ(make_warp(M::kind, M::identity(), kFrame).params, id.params);
  const PointSet s = integer_points<M>(id, rng, 50);
  const auto fit = fit_least_squares<M>(s.prev, s.cur);
  ASSERT_TRUE(fit.has_value());
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(fit->params[i], id.params[i], 1e-9) << i;
  EXPECT_LT(cv::norm(cv::Mat(fit->H_cur_prev - cv::Matx33d::eye())), 1e-6);
  // map then inverse_map returns the point, for a non-trivial warp too.
  const Warp w = warp_of<M>(random_dyadic_params<M>(rng));
  for (const auto& p : s.prev) {
    const auto back = inverse_map(w, w.map(p));
    ASSERT_TRUE(back.has_value());
    EXPECT_LT(cv::norm(*back - cv::Point2d(p)), 1e-6);
  }
}

TYPED_TEST(LinearModel, RejectsUnderDeterminedAndDegenerateInput) {
  using M = TypeParam;
  const int need = min_correspondences(M::kind);
  std::vector<cv::Point2f> few(static_cast<std::size_t>(need - 1), cv::Point2f(1, 2));
  for (std::size_t i = 0; i < few.size(); ++i) few[i] += cv::Point2f(float(i * 13 % 7), float(i * 5));
  EXPECT_FALSE(fit_least_squares<M>(few, few).has_value());
  // All points on one line: never enough for the models with independent x and y rows.
  std::vector<cv::Point2f> line;
  for (int i = 0; i < 40; ++i) line.emplace_back(float(3 * i), float(2 * i + 1));
  if (M::kind != WarpModelKind::Similarity) {
    EXPECT_FALSE(fit_least_squares<M>(line, line).has_value());
  }
  // A `use` mask that leaves too few points.
  std::vector<std::uint8_t> use(line.size(), 0);
  use[0] = 1;
  EXPECT_FALSE(fit_least_squares<M>(line, line, use).has_value());
}

TYPED_TEST(LinearModel, WarpImagerWarpsPrevOntoCur) {
  using M = TypeParam;
  std::mt19937 rng(14);
  WarpImager imager;
  cv::Mat warped, mask;
  for (int trial = 0; trial < 3; ++trial) {
    const Warp w = warp_of<M>(random_dyadic_params<M>(rng));
    // prev(p) = T(w(p)) and cur(q) = T(q): the scene point at p in prev is at w(p) in cur.
    const cv::Mat prev = test::sample_texture(kFrame, [&](cv::Point2d p) { return w.map(p); });
    const cv::Mat cur = test::sample_texture(kFrame, [](cv::Point2d q) { return q; });
    imager.warp(prev, w, warped, &mask);
    ASSERT_EQ(warped.type(), CV_32FC1);
    ASSERT_EQ(mask.type(), CV_8UC1);
    cv::Mat inner;
    cv::erode(mask, inner, cv::Mat(), cv::Point(-1, -1), 2);
    ASSERT_GT(cv::countNonZero(inner), kFrame.area() / 2);
    cv::Mat diff, unwarped;
    cv::absdiff(warped, cur, diff);
    const double err = cv::mean(diff, inner)[0];
    cv::absdiff(prev, cur, unwarped);
    const double err_unwarped = cv::mean(unwarped, inner)[0];
    EXPECT_LT(err, 0.5) << "trial " << trial;
    EXPECT_GT(err_unwarped, 5.0) << "the test must be able to tell a warp from none";
    // The mask says where the source lies inside prev (away from the boundary by 1 px).
    int wrong = 0;
    for (int y = 0; y < kFrame.height; y += 3) {
      for (int x = 0; x < kFrame.width; x += 3) {
        const auto src = inverse_map(w, {double(x), double(y)});
        ASSERT_TRUE(src.has_value());
        const bool inside = src->x >= 1 && src->y >= 1 && src->x <= kFrame.width - 2 && src->y <= kFrame.height - 2;
        const bool outside = src->x < -1 || src->y < -1 || src->x > kFrame.width || src->y > kFrame.height;
        if ((inside && !mask.at<std::uint8_t>(y, x)) || (outside && mask.at<std::uint8_t>(y, x))) ++wrong;
      }
    }
    EXPECT_EQ(wrong, 0);
  }
}

TEST(Warp, RescaledWarpMapsScaledPointsToScaledImages) {
  // Every model, isotropic and anisotropic scales: rescale_warp(w, S).map(S p) == S w.map(p),
  // and H_cur_prev agrees for the models where it is exact.
  const std::vector<std::pair<WarpModelKind, std::vector<double>>> warps = {
      {WarpModelKind::Similarity, {0.98, 0.03, 4.5, -2.25}},
      {WarpModelKind::Affine, {1.02, 0.04, -3.0, -0.05, 0.97, 2.5}},
      {WarpModelKind::Bilinear, {1.01, 0.02, 1.5, 1e-4, -0.03, 0.99, -2.0, -2e-4}},
      {WarpModelKind::PseudoPerspective, {1.01, 0.02, 1.5, 1e-4, -2e-4, -0.03, 0.99, -2.0, 3e-4, -1e-4}},
      {WarpModelKind::Homography, {1.01, 0.02, 1.5, -0.03, 0.99, -2.0, 2e-5, -3e-5}},
  };
  for (const cv::Point2d scale : {cv::Point2d(2.0, 2.0), cv::Point2d(2.0, 1.5), cv::Point2d(0.5, 0.75)}) {
    const cv::Size big(static_cast<int>(kFrame.width * scale.x), static_cast<int>(kFrame.height * scale.y));
    for (const auto& [kind, params] : warps) {
      const Warp w = make_warp(kind, params, kFrame);
      const Warp r = rescale_warp(w, scale, big);
      const bool exact_h = r.model != WarpModelKind::Bilinear && r.model != WarpModelKind::PseudoPerspective;
      for (int y = 0; y < kFrame.height; y += 20) {
        for (int x = 0; x < kFrame.width; x += 20) {
          const cv::Point2d q = w.map({double(x), double(y)});
          const cv::Point2d want(q.x * scale.x, q.y * scale.y);
          const cv::Point2d p(x * scale.x, y * scale.y);
          ASSERT_LT(cv::norm(r.map(p) - want), 1e-9) << to_string(kind) << " at " << p << ", scale " << scale;
          if (!exact_h) continue;
          const cv::Vec3d h = r.H_cur_prev * cv::Vec3d(p.x, p.y, 1.0);
          ASSERT_LT(cv::norm(cv::Point2d(h[0] / h[2], h[1] / h[2]) - want), 1e-9) << to_string(kind);
        }
      }
      const bool widened = kind == WarpModelKind::Similarity && scale.x != scale.y;
      EXPECT_EQ(r.model, widened ? WarpModelKind::Affine : kind);
    }
  }
  EXPECT_THROW((void)rescale_warp(Warp{}, {0.0, 1.0}, kFrame), std::invalid_argument);
}

TEST(Warp, HomographyFitAndMakeWarpAreExact) {
  const cv::Matx33d H(1.02, 0.01, 4.0, -0.015, 0.99, -2.5, 1e-5, -2e-5, 1.0);
  const Warp truth = make_warp(WarpModelKind::Homography, std::array<double, 8>{1.02, 0.01, 4.0, -0.015, 0.99, -2.5, 1e-5, -2e-5}, kFrame);
  EXPECT_LT(cv::norm(cv::Mat(truth.H_cur_prev - H)), 1e-12);
  std::vector<cv::Point2f> p, q;
  for (int y = 0; y < 240; y += 20)
    for (int x = 0; x < 320; x += 20) p.emplace_back(x, y), q.emplace_back(truth.map(cv::Point2d(x, y)));
  const auto fit = fit_warp(WarpModelKind::Homography, p, q);
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT(mean_grid_error(*fit, truth, kFrame), 1e-3);
}

// Our homography fit minimises the same transfer error as cv::findHomography method 0, so on
// noisy points both land on the same least-squares homography; and it refuses what
// determines no homography.
TEST(Warp, HomographyFitIsTheTransferErrorLeastSquares) {
  const Warp truth = make_warp(WarpModelKind::Homography, std::array<double, 8>{0.97, 0.03, 6.0, -0.02, 1.01, -3.5, 4e-4, -3e-4}, kFrame);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.7f);
  std::uniform_real_distribution<float> ux(0.0f, 319.0f), uy(0.0f, 239.0f);
  std::vector<cv::Point2f> p, q;
  for (int i = 0; i < 150; ++i) {
    const cv::Point2f a(ux(rng), uy(rng));
    const cv::Point2d b = truth.map(cv::Point2d(a));
    p.push_back(a), q.emplace_back(static_cast<float>(b.x) + noise(rng), static_cast<float>(b.y) + noise(rng));
  }
  const auto fit = fit_warp(WarpModelKind::Homography, p, q);
  ASSERT_TRUE(fit.has_value());
  const cv::Mat H_cv = cv::findHomography(p, q, 0);
  Warp opencv = Warp::identity(WarpModelKind::Homography);
  const cv::Matx33d h(H_cv);
  opencv.H_cur_prev = h * (1.0 / h(2, 2));
  for (int k = 0; k < 8; ++k) opencv.params[k] = opencv.H_cur_prev.val[k];
  auto transfer = [&](const Warp& w) {
    double c = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const cv::Point2d d = w.map(cv::Point2d(p[i])) - cv::Point2d(q[i]);
      c += d.dot(d);
    }
    return c;
  };
  EXPECT_LE(transfer(*fit), transfer(opencv) * (1 + 1e-6));
  EXPECT_LT(mean_grid_error(*fit, opencv, kFrame), 1e-3);
  EXPECT_GT(mean_grid_error(*fit, truth, kFrame), 0.0);  // noisy: the fit, not the truth
  EXPECT_LT(mean_grid_error(*fit, truth, kFrame), 0.3);
  // Three points, or points on one line, determine no homography.
  EXPECT_FALSE(fit_warp(WarpModelKind::Homography, std::span(p).first(3), std::span(q).first(3)).has_value());
  std::vector<cv::Point2f> line_p, line_q;
  for (int i = 0; i < 10; ++i) line_p.emplace_back(10.0f * i, 5.0f * i + 3), line_q.emplace_back(10.0f * i + 1, 5.0f * i + 4);
  EXPECT_FALSE(fit_warp(WarpModelKind::Homography, line_p, line_q).has_value());
}

TEST(Warp, SimilarityAndAffineMatricesAreExact) {
  const Warp s = make_warp(WarpModelKind::Similarity, std::array<double, 4>{0.98, 0.05, 3, -4}, kFrame);
  const Warp a = make_warp(WarpModelKind::Affine, std::array<double, 6>{0.98, -0.05, 3, 0.05, 0.98, -4}, kFrame);
  EXPECT_LT(cv::norm(cv::Mat(s.H_cur_prev - a.H_cur_prev)), 1e-15);
  EXPECT_LT(mean_grid_error(s, a, kFrame), 1e-12);
}

TEST(Warp, BilinearHomographyStandInIsCloseForMildWarps) {
  const Warp b = make_warp(WarpModelKind::Bilinear, std::array<double, 8>{1.01, 0.0, 2.0, 2e-5, 0.0, 0.99, -1.0, 1e-5}, kFrame);
  Warp h = Warp::identity(WarpModelKind::Homography);
  h.H_cur_prev = b.H_cur_prev;
  const auto& H = b.H_cur_prev;
  h.params = {H(0, 0) / H(2, 2), H(0, 1) / H(2, 2), H(0, 2) / H(2, 2), H(1, 0) / H(2, 2), H(1, 1) / H(2, 2),
              H(1, 2) / H(2, 2), H(2, 0) / H(2, 2), H(2, 1) / H(2, 2), 0, 0};
  // The bilinear term moves the far corner by ~1.5 px; the stand-in must do much better
  // than the affine part alone would.
  EXPECT_LT(mean_grid_error(h, b, kFrame), 0.3);
  EXPECT_GT(cv::norm(cv::Mat(b.H_cur_prev - cv::Matx33d::eye())), 1e-3);
}

TEST(Warp, GridErrorOfATranslation) {
  const Warp a = Warp::identity(WarpModelKind::Affine);
  const Warp b = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 3, 0, 1, 4}, kFrame);
  EXPECT_DOUBLE_EQ(mean_grid_error(a, b, kFrame), 5.0);
  EXPECT_DOUBLE_EQ(median_grid_error(a, b, kFrame), 5.0);
  const Warp r = make_warp(WarpModelKind::Similarity, std::array<double, 4>{1, 0.01, 0, 0}, {});
  // A rotation about the origin: error grows with the distance from it.
  EXPECT_GT(mean_grid_error(a, r, kFrame), median_grid_error(a, r, cv::Size(8, 8)));
}

TEST(Warp, ImagerUsesOpenCvDirectionForAffineAndHomography) {
  // dst(q) = prev(w^-1(q)): a white dot at (100, 80) in prev lands at w(100, 80).
  cv::Mat prev(kFrame, CV_8UC1, cv::Scalar(0));
  prev.at<std::uint8_t>(80, 100) = 255;
  WarpImager imager;
  cv::Mat dst, mask;
  for (auto w : {make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 5, 0, 1, 3}, kFrame),
                 make_warp(WarpModelKind::Homography, std::array<double, 8>{1, 0, 5, 0, 1, 3, 0, 0}, kFrame),
                 make_warp(WarpModelKind::Bilinear, std::array<double, 8>{1, 0, 5, 0, 0, 1, 3, 0}, kFrame)}) {
    imager.warp(prev, w, dst, &mask);
    cv::Point at;
    cv::minMaxLoc(dst, nullptr, nullptr, nullptr, &at);
    EXPECT_EQ(at, cv::Point(105, 83)) << to_string(w.model);
    EXPECT_EQ(mask.at<std::uint8_t>(1, 1), 0) << to_string(w.model);  // source (-4, -2) is outside
    EXPECT_EQ(mask.at<std::uint8_t>(100, 100), 255) << to_string(w.model);
  }
}

TEST(Warp, ComposedWarpsMapThroughTheMiddleFrame) {
  const Warp w_b_a = make_warp(WarpModelKind::Similarity, std::array<double, 4>{0.99, 0.02, 3.0, -1.5}, kFrame);
  const Warp w_c_b = make_warp(WarpModelKind::Affine, std::array<double, 6>{1.01, 0.03, -2.0, -0.02, 0.98, 4.0}, kFrame);
  const Warp h_c_b = make_warp(WarpModelKind::Homography,
                               std::array<double, 8>{1.01, 0.02, 1.5, -0.03, 0.99, -2.0, 2e-5, -3e-5}, kFrame);
  const Warp linear = compose_warps(w_c_b, w_b_a, kFrame);
  const Warp projective = compose_warps(h_c_b, w_b_a, kFrame);
  EXPECT_EQ(linear.model, WarpModelKind::Affine);
  EXPECT_EQ(projective.model, WarpModelKind::Homography);
  for (int y = 0; y < kFrame.height; y += 40) {
    for (int x = 0; x < kFrame.width; x += 40) {
      const cv::Point2d p(x, y);
      EXPECT_LT(cv::norm(linear.map(p) - w_c_b.map(w_b_a.map(p))), 1e-9) << p;
      EXPECT_LT(cv::norm(projective.map(p) - h_c_b.map(w_b_a.map(p))), 1e-9) << p;
    }
  }
}
