#include "egotrack/synthetic/scene3d.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ground_truth.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/io/mot.hpp"
#include "io/image_file.hpp"

namespace egotrack {

namespace {

template <class T>
void require(bool ok, std::string_view key, const T& value, std::string_view rule) {
  if (!ok) throw ConfigError(fmt::format("scene3d.{} ({}) must {}", key, value, rule));
}

}  // namespace

void validate(const Scene3dConfig& c) {
  require(c.frames >= 2 && c.frames <= 100000, "frames", c.frames, "lie in [2, 100000]");
  require(c.size.width >= 32 && c.size.width <= 4096, "size.width", c.size.width, "lie in [32, 4096]");
  require(c.size.height >= 32 && c.size.height <= 4096, "size.height", c.size.height, "lie in [32, 4096]");
  require(c.fov_deg >= 10 && c.fov_deg <= 150, "fov_deg", c.fov_deg, "lie in [10, 150]");
  require(c.speed >= 0 && c.speed <= 5, "speed", c.speed, "lie in [0, 5] metres per frame");
  require(std::abs(c.yaw_amplitude_deg) <= 45, "yaw_amplitude_deg", c.yaw_amplitude_deg, "lie in [-45, 45]");
  require(std::abs(c.yaw_rate_deg) <= 10, "yaw_rate_deg", c.yaw_rate_deg, "lie in [-10, 10]");
  require(c.camera_height > 0.1 && c.camera_height <= 20, "camera_height", c.camera_height, "lie in (0.1, 20]");
  require(c.objects >= 0 && c.objects <= 32, "objects", c.objects, "lie in [0, 32]");
  require(c.object_coverage >= 0 && c.object_coverage <= 0.8, "object_coverage", c.object_coverage,
          "lie in [0, 0.8]");
  for (int i = 0; i < 3; ++i) {
    require(c.object_speed[i] >= 0 && c.object_speed[i] <= 5, "object_speed", c.object_speed[i],
            "have components in [0, 5] metres per frame");
    require(c.object_range[i] >= 0 && c.object_range[i] <= 20, "object_range", c.object_range[i],
            "have components in [0, 20] metres");
  }
  require(c.far_contrast >= 0 && c.far_contrast <= 1, "far_contrast", c.far_contrast, "lie in [0, 1]");
  require(c.noise_sigma >= 0 && c.noise_sigma <= 50, "noise_sigma", c.noise_sigma, "lie in [0, 50]");
  require(c.fps > 0, "fps", c.fps, "be positive");
  require(c.supersample >= 1 && c.supersample <= 4, "supersample", c.supersample, "lie in [1, 4]");
  require(c.imu_rotation_noise_deg >= 0, "imu_rotation_noise_deg", c.imu_rotation_noise_deg, "not be negative");
  require(c.imu_translation_noise >= 0, "imu_translation_noise", c.imu_translation_noise, "not be negative");
  require(c.stereo_baseline > 0 && c.stereo_baseline <= 5, "stereo_baseline", c.stereo_baseline, "lie in (0, 5]");
  require(c.street_half_width >= 3 && c.street_half_width <= 30, "street_half_width", c.street_half_width,
          "lie in [3, 30] metres");
  require(c.parked_share >= 0 && c.parked_share <= 1, "parked_share", c.parked_share, "lie in [0, 1]");
  require(c.along_share >= 0 && c.along_share <= 1, "along_share", c.along_share, "lie in [0, 1]");
  require(c.walker_depth[0] >= 1 && c.walker_depth[1] >= c.walker_depth[0] && c.walker_depth[1] <= 200,
          "walker_depth", fmt::format("{}, {}", c.walker_depth[0], c.walker_depth[1]),
          "be a range within [1, 200] metres");
  require(c.walker_speed[0] >= 0 && c.walker_speed[1] >= c.walker_speed[0] && c.walker_speed[1] <= 10,
          "walker_speed", fmt::format("{}, {}", c.walker_speed[0], c.walker_speed[1]),
          "be a range within [0, 10] metres per second");
}

namespace {

constexpr double kDeg = CV_PI / 180.0;

/// A textured rectangle: origin corner, extents along two orthogonal unit axes, texture.
struct Plane {
  cv::Vec3d origin;      // world corner
  cv::Vec3d u_axis;      // unit
  cv::Vec3d v_axis;      // unit
  double width = 0;      // metres along u
  double height = 0;     // metres along v
  double texel = 0.02;   // metres per texture pixel
  const cv::Mat* texture = nullptr;
  bool tiled = false;    // repeat the texture (BORDER_WRAP) instead of stretching it
  int label = 0;         // 0 = background, k = moving object k
};

/// A moving object, anchored in the camera frame of each frame plus its own 3-D oscillation.
struct Object {
  cv::Vec3d centre_cam0;  // centre in the camera frame at frame 1
  double width = 0, height = 0;
  cv::Vec3d speed, range, start;  // per axis: signed speed, bounce half-range, start in [0, 4 range)
  double yaw_amplitude = 0, yaw_omega = 0, yaw_phase = 0;
  cv::Mat texture;
  int label = 0;
};

cv::Vec3d cross(const cv::Vec3d& a, const cv::Vec3d& b) { return a.cross(b); }

/// Procedural texture: smooth colour noise, plus many rectangles and discs (corners and blobs
/// for detectors at several scales).
cv::Mat make_texture(cv::Size size, std::mt19937& rng, double contrast, bool saturated) {
  std::uniform_int_distribution<int> colour(0, 255);
  cv::Mat low(std::max(2, size.height / 48), std::max(2, size.width / 48), CV_8UC3);
  for (int y = 0; y < low.rows; ++y) {
    for (int x = 0; x < low.cols; ++x) {
      const int base = 128;
      low.at<cv::Vec3b>(y, x) = cv::Vec3b(
          cv::saturate_cast<uchar>(base + (colour(rng) - 128) * contrast * 0.6),
          cv::saturate_cast<uchar>(base + (colour(rng) - 128) * contrast * 0.6),
          cv::saturate_cast<uchar>(base + (colour(rng) - 128) * contrast * 0.6));
    }
  }
  cv::Mat tex;
  cv::resize(low, tex, size, 0, 0, cv::INTER_CUBIC);
  const int shapes = size.area() / 900;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < shapes; ++i) {
    cv::Scalar c;
    if (saturated) {
      c = cv::Scalar(colour(rng) > 128 ? 230 : 30, colour(rng), colour(rng) > 128 ? 220 : 40);
    } else {
      const double g = 128 + (colour(rng) - 128) * contrast;
      c = cv::Scalar(g + (colour(rng) - 128) * 0.25 * contrast, g + (colour(rng) - 128) * 0.25 * contrast,
                     g + (colour(rng) - 128) * 0.25 * contrast);
    }
    const int w = 4 + static_cast<int>(std::pow(unit(rng), 2.0) * size.width / 6.0);
    const int h = 4 + static_cast<int>(std::pow(unit(rng), 2.0) * size.height / 6.0);
    const cv::Point p(static_cast<int>(unit(rng) * size.width), static_cast<int>(unit(rng) * size.height));
    if (unit(rng) < 0.7) {
      cv::rectangle(tex, cv::Rect(p.x, p.y, w, h), c, cv::FILLED, cv::LINE_AA);
    } else {
      cv::circle(tex, p, std::max(2, w / 2), c, cv::FILLED, cv::LINE_AA);
    }
  }
  return tex;
}

/// Clips a convex polygon (camera coordinates) to the half-space n.X + d >= 0.
void clip(std::vector<cv::Vec3d>& poly, const cv::Vec3d& n, double d, std::vector<cv::Vec3d>& scratch) {
  scratch.clear();
  const std::size_t m = poly.size();
  for (std::size_t i = 0; i < m; ++i) {
    const cv::Vec3d& a = poly[i];
    const cv::Vec3d& b = poly[(i + 1) % m];
    const double da = n.dot(a) + d, db = n.dot(b) + d;
    if (da >= 0) scratch.push_back(a);
    if ((da >= 0) != (db >= 0)) scratch.push_back(a + (b - a) * (da / (da - db)));
  }
  poly.swap(scratch);
}

/// Render buffers of one view, reused across frames.
struct View {
  cv::Mat color;   // CV_8UC3
  cv::Mat invz;    // CV_32F, 1 / z-depth, 0 where nothing was drawn
  cv::Mat label;   // CV_8U
  cv::Mat warped;  // scratch
  cv::Mat mask;    // scratch
  std::vector<cv::Vec3d> poly, scratch;
  std::vector<cv::Point> pts;
};

void render_plane(const Plane& pl, const cv::Matx33d& K, const CameraPose& pose, View& v) {
  const cv::Size size = v.color.size();
  const cv::Matx33d R_cam_world = pose.R_world_cam.t();
  const cv::Vec3d o = R_cam_world * (pl.origin - pose.centre);
  const cv::Vec3d U = R_cam_world * pl.u_axis, V = R_cam_world * pl.v_axis;
  v.poly = {o, o + U * pl.width, o + U * pl.width + V * pl.height, o + V * pl.height};
  // Clip to z >= near and to the frustum widened by 2 px, so every projected vertex is finite
  // and near the image (fillPoly then needs no huge coordinates).
  const double near = 0.05, m = 2.0;
  const cv::Vec3d k0(K(0, 0), K(0, 1), K(0, 2)), k1(K(1, 0), K(1, 1), K(1, 2)), ez(0, 0, 1);
  clip(v.poly, ez, -near, v.scratch);
  clip(v.poly, k0 + ez * m, 0, v.scratch);                                   // u >= -m
  clip(v.poly, ez * (size.width - 1 + m) - k0, 0, v.scratch);               // u <= w-1+m
  clip(v.poly, k1 + ez * m, 0, v.scratch);                                   // v >= -m
  clip(v.poly, ez * (size.height - 1 + m) - k1, 0, v.scratch);              // v <= h-1+m
  if (v.poly.size() < 3) return;
  constexpr int kShift = 4;
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  v.pts.clear();
  for (const auto& X : v.poly) {
    const cv::Vec3d p = K * X;
    const double x = p[0] / p[2], y = p[1] / p[2];
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    v.pts.emplace_back(cvRound(x * (1 << kShift)), cvRound(y * (1 << kShift)));
  }
  const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0))),
                                cv::Point(static_cast<int>(std::ceil(x1)) + 1, static_cast<int>(std::ceil(y1)) + 1)) &
                       cv::Rect(cv::Point(0, 0), size);
  if (roi.empty()) return;
  for (auto& p : v.pts) p -= cv::Point(roi.x << kShift, roi.y << kShift);
  v.mask.create(roi.size(), CV_8U);
  v.mask.setTo(0);
  cv::fillPoly(v.mask, std::vector<std::vector<cv::Point>>{v.pts}, cv::Scalar(255), cv::LINE_8, kShift);

  // Texture pixel (s, t) -> camera point o + s*texel*U + t*texel*V -> image: H = K [texel U | texel V | o].
  const cv::Matx33d M(U[0] * pl.texel, V[0] * pl.texel, o[0], U[1] * pl.texel, V[1] * pl.texel, o[1],
                      U[2] * pl.texel, V[2] * pl.texel, o[2]);
  const cv::Matx33d shift(1, 0, -roi.x, 0, 1, -roi.y, 0, 0, 1);
  const cv::Matx33d H_roi_tex = shift * K * M;
  cv::warpPerspective(*pl.texture, v.warped, H_roi_tex, roi.size(), cv::INTER_LINEAR,
                      pl.tiled ? cv::BORDER_WRAP : cv::BORDER_REPLICATE);

  // Inverse depth is affine in pixel coordinates on a plane: 1/z = n.K^-1 [x y 1] / (n.o).
  const cv::Vec3d n = cross(U, V);
  const double d = n.dot(o);
  if (std::abs(d) < 1e-9) return;  // seen edge-on
  const cv::Vec3d g = K.inv().t() * n * (1.0 / d);  // 1/z = g0 x + g1 y + g2
  for (int r = 0; r < roi.height; ++r) {
    const int y = roi.y + r;
    const uchar* mk = v.mask.ptr<uchar>(r);
    const cv::Vec3b* src = v.warped.ptr<cv::Vec3b>(r);
    float* iz = v.invz.ptr<float>(y) + roi.x;
    cv::Vec3b* dst = v.color.ptr<cv::Vec3b>(y) + roi.x;
    uchar* lb = v.label.ptr<uchar>(y) + roi.x;
    const double row = g[1] * y + g[2];
    for (int c = 0; c < roi.width; ++c) {
      if (!mk[c]) continue;
      const float w = static_cast<float>(g[0] * (roi.x + c) + row);
      if (w > 0 && w > iz[c]) {
        iz[c] = w;
        dst[c] = src[c];
        lb[c] = static_cast<uchar>(pl.label);
      }
    }
  }
}

cv::Matx33d yaw_matrix(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}

/// The static world: ground, enclosing walls and sky, facades at several depths.
struct World {
  std::deque<cv::Mat> textures;  // owned; planes point into it (a deque never moves its elements)
  std::vector<Plane> planes;
};

World build_world(const Scene3dConfig& cfg, std::mt19937& rng) {
  World w;
  const double h = cfg.camera_height;
  auto add = [&](cv::Vec3d origin, cv::Vec3d u, cv::Vec3d v, double width, double height, double texel,
                 cv::Size tex_size, bool tiled, double contrast) {
    w.textures.push_back(make_texture(tex_size, rng, contrast, false));
    Plane p;
    p.origin = origin, p.u_axis = u, p.v_axis = v, p.width = width, p.height = height;
    p.texel = texel, p.texture = &w.textures.back(), p.tiled = tiled;
    w.planes.push_back(p);
  };
  auto sized = [](double width, double height, double texel) {
    return cv::Size(std::clamp(static_cast<int>(width / texel), 8, 2048),
                    std::clamp(static_cast<int>(height / texel), 8, 2048));
  };
  const cv::Vec3d ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
  const double far = 110, side = 70, top = -60;
  // Ground y = h, tiled; sky y = top; enclosing walls, so every ray hits something.
  add({-side, h, -30}, ex, ez, 2 * side, far + 30, 0.025, {1024, 1024}, true, 0.8);
  const double haze = cfg.far_contrast;
  add({-side, top, -30}, ex, ez, 2 * side, far + 30, 0.25, {512, 512}, true, 0.5 * haze);
  add({-side, top, far}, ex, ey, 2 * side, h - top, 0.12, {1024, 512}, true, haze);
  add({-side, top, -30}, ez, ey, far + 30, h - top, 0.12, {1024, 512}, true, haze);
  add({side, top, -30}, ez, ey, far + 30, h - top, 0.12, {1024, 512}, true, haze);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  // Street facades on both sides (planes x = const) at several offsets, in segments along z.
  for (int s : {-1, 1}) {
    double z = -10;
    while (z < 90) {
      const double len = 8 + 14 * U(rng), height = 5 + 12 * U(rng), x = s * (6 + 6 * U(rng));
      const double texel = 0.03;
      add({x, h - height, z}, ez, ey, len, height, texel, sized(len, height, texel), false, 0.9);
      z += len + 4 * U(rng);
    }
  }
  // Frontal buildings (planes z = const) at several depths across the road.
  for (int i = 0; i < 7; ++i) {
    const double z = 30 + 55 * U(rng), width = 6 + 12 * U(rng), height = 6 + 16 * U(rng);
    const double x = -35 + 70 * U(rng) - width / 2, texel = 0.04;
    add({x, h - height, z}, ex, ey, width, height, texel, sized(width, height, texel), false, 0.9);
  }
  return w;
}

std::vector<Object> build_objects(const Scene3dConfig& cfg, const cv::Matx33d& K, std::mt19937& rng) {
  std::vector<Object> objects;
  if (cfg.objects == 0 || cfg.object_coverage <= 0) return objects;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double W = cfg.size.width, H = cfg.size.height, f = K(0, 0);
  const double area = cfg.object_coverage * W * H / cfg.objects;
  // Objects sit side by side in horizontal slots, so their areas add up to the target coverage.
  const double slot = W / cfg.objects;
  for (int i = 0; i < cfg.objects; ++i) {
    Object o;
    o.label = i + 1;
    const double aspect = 0.6 + 0.9 * U(rng);
    double w_px = std::sqrt(area * aspect);
    w_px = std::min(w_px, 0.92 * slot);
    double h_px = std::min(area / w_px, 0.9 * H);
    w_px = std::min(area / h_px, 0.92 * slot);
    const double x_px = (i + 0.5) * slot + (U(rng) - 0.5) * (slot - w_px) * 0.5;
    const double y_px = K(1, 2) + (U(rng) - 0.5) * std::max(0.0, H - h_px) * 0.3;
    // Keep the object's bottom above the ground: z <= f * height / (bottom row - cy).
    const double below = y_px + h_px / 2 - K(1, 2);
    double z_max = 14;
    if (below > 1) z_max = std::min(z_max, 0.9 * f * cfg.camera_height / below);
    const double z_min = std::min(4.0, 0.7 * z_max);
    const double Z = z_min + (z_max - z_min) * U(rng);
    o.centre_cam0 = {(x_px - K(0, 2)) * Z / K(0, 0), (y_px - K(1, 2)) * Z / K(1, 1), Z};
    o.width = w_px * Z / K(0, 0);
    o.height = h_px * Z / K(1, 1);
    const double scale = Z / 10.0;
    for (int a = 0; a < 3; ++a) {
      const double depth_scale = scale;
      o.speed[a] = cfg.object_speed[a] * depth_scale * (0.6 + 0.8 * U(rng)) * (U(rng) < 0.5 ? -1 : 1);
      o.range[a] = cfg.object_range[a] * depth_scale;
      o.start[a] = 4 * o.range[a] * U(rng);
    }
    o.yaw_amplitude = 10 * kDeg * U(rng);
    o.yaw_omega = 0.1 + 0.1 * U(rng);
    o.yaw_phase = 2 * CV_PI * U(rng);
    // As many texture pixels per image pixel as the facades, so objects carry as many corners
    // per area as the background (the feature share then follows the coverage).
    const double texel = std::max(o.width, o.height) / 400.0;
    o.texture = make_texture(cv::Size(std::clamp(static_cast<int>(o.width / texel), 16, 1024),
                                      std::clamp(static_cast<int>(o.height / texel), 16, 1024)),
                             rng, 0.9, false);
    objects.push_back(std::move(o));
  }
  return objects;
}

/// The object as a world plane at frame index t (0-based), given the camera pose then.
Plane object_plane(const Object& o, double t, const CameraPose& pose) {
  cv::Vec3d c = o.centre_cam0;
  // Triangle wave of period 4 range: constant speed, reflected at +-range.
  auto bounce = [](double u, double range) {
    if (range <= 0) return u;
    const double x = std::fmod(u / range, 4.0);
    const double w = x < 0 ? x + 4 : x;
    return range * (w < 1 ? w : w < 3 ? 2 - w : w - 4);
  };
  for (int a = 0; a < 3; ++a) {
    c[a] += bounce(o.start[a] + o.speed[a] * t, o.range[a]) - bounce(o.start[a], o.range[a]);
  }
  const cv::Matx33d R_cam_obj = yaw_matrix(o.yaw_amplitude * std::sin(o.yaw_omega * t + o.yaw_phase));
  const cv::Vec3d u = R_cam_obj * cv::Vec3d(1, 0, 0), v = R_cam_obj * cv::Vec3d(0, 1, 0);
  const cv::Vec3d corner = c - u * (o.width / 2) - v * (o.height / 2);
  Plane p;
  p.origin = pose.R_world_cam * corner + pose.centre;
  p.u_axis = pose.R_world_cam * u;
  p.v_axis = pose.R_world_cam * v;
  p.width = o.width, p.height = o.height;
  p.texel = o.width / o.texture.cols;
  p.texture = &o.texture;
  p.tiled = false;
  p.label = o.label;
  return p;
}

std::vector<CameraPose> camera_path(const Scene3dConfig& cfg) {
  std::vector<CameraPose> poses;
  cv::Vec3d c(0, 0, 0);
  for (int i = 0; i < cfg.frames; ++i) {
    CameraPose p;
    p.frame = i + 1;
    double yaw = 0;
    switch (cfg.path) {
      case CameraPath::Forward:
        yaw = cfg.yaw_amplitude_deg * kDeg * std::sin(2 * CV_PI * i / 30.0);
        if (i > 0) c += cv::Vec3d(0, 0, cfg.speed);
        break;
      case CameraPath::Turning:
        yaw = cfg.yaw_rate_deg * kDeg * i;
        if (i > 0) c += yaw_matrix(yaw) * cv::Vec3d(0, 0, cfg.speed);
        break;
      case CameraPath::Lateral:
        if (i > 0) c += cv::Vec3d(cfg.speed, 0, 0);
        break;
    }
    p.R_world_cam = yaw_matrix(yaw);
    p.centre = c;
    poses.push_back(p);
  }
  return poses;
}


// ---------------------------------------------------------------------------------------------
// The street layout.

/// The street's centre line, arc length s from the camera's start: heading theta(s) =
/// theta0 + kappa s (yaw about y), tangent (sin, 0, cos), right (cos, 0, -sin).
struct Centreline {
  cv::Vec3d origin;
  double theta0 = 0, kappa = 0;
  [[nodiscard]] double heading(double s) const { return theta0 + kappa * s; }
  [[nodiscard]] cv::Vec3d tangent(double s) const { return {std::sin(heading(s)), 0, std::cos(heading(s))}; }
  [[nodiscard]] cv::Vec3d right(double s) const { return {std::cos(heading(s)), 0, -std::sin(heading(s))}; }
  [[nodiscard]] cv::Vec3d point(double s) const {
    if (std::abs(kappa) < 1e-9) return origin + tangent(0) * s;
    const double a = theta0, b = heading(s);
    return origin + cv::Vec3d(std::cos(a) - std::cos(b), 0, std::sin(b) - std::sin(a)) * (1.0 / kappa);
  }
  /// (point on the line, lateral offset n along right) -> world, at height y.
  [[nodiscard]] cv::Vec3d at(double s, double n, double y) const {
    cv::Vec3d p = point(s) + right(s) * n;
    p[1] = y;
    return p;
  }
};

/// A walker: a billboard (torso and legs, head) standing on the ground, walking in a straight
/// line at constant speed in the world.
struct Walker {
  cv::Vec3d foot_mid;   // world position of the foot centre at the middle frame
  cv::Vec3d velocity;   // metres per frame
  cv::Vec3d facing_u;   // unit, horizontal: the billboard's width axis
  double width = 0.5, height = 1.75;
  double t_mid = 0;
  cv::Mat texture, head_texture;
  int label = 0;
};

/// Where the camera's path runs: forward and lateral along a straight street, turning along a
/// curve concentric with the camera's; the lateral camera moves along the street looking
/// across it from its right side.
Centreline street_centreline(const Scene3dConfig& cfg) {
  constexpr double kCameraOffset = 0.5;  // metres right of the centre line
  Centreline c;
  const cv::Vec3d ex(1, 0, 0), ez(0, 0, 1);
  switch (cfg.path) {
    // The parked vehicles take 1.2-2.95 m from the centre line (street_half_width 5): the
    // camera drives 0.5 m right of it, clear of them.
    case CameraPath::Forward: c.origin = -ex * kCameraOffset; break;
    case CameraPath::Turning: {
      const double rate = cfg.yaw_rate_deg * kDeg;
      const double r_cam = std::abs(rate) > 1e-9 && cfg.speed > 0 ? cfg.speed / rate : 0.0;
      c.origin = -ex * kCameraOffset;
      // The camera runs right of the centre line, on the inner side of a right turn.
      if (r_cam != 0) c.kappa = 1.0 / (r_cam + (r_cam > 0 ? kCameraOffset : -kCameraOffset));
      break;
    }
    case CameraPath::Lateral:
      // Along x, right of it is -z: the camera drives 1 m right of the centre, looking across
      // the street (+z) at the parked vehicles, the sidewalk and the facades of the left side.
      c.theta0 = CV_PI / 2;
      c.origin = ez * 1.0;
      break;
  }
  return c;
}

void build_street(const Scene3dConfig& cfg, const Centreline& line, double s_end, World& w, std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double h = cfg.camera_height, hw = cfg.street_half_width;
  const cv::Vec3d ey(0, 1, 0);
  auto add = [&](cv::Vec3d origin, cv::Vec3d u, cv::Vec3d v, double width, double height, double texel, bool tiled,
                 double contrast, cv::Size tex_size = {}) {
    if (tex_size.empty()) {
      tex_size = cv::Size(std::clamp(static_cast<int>(width / texel), 8, 2048),
                          std::clamp(static_cast<int>(height / texel), 8, 2048));
    }
    w.textures.push_back(make_texture(tex_size, rng, contrast, false));
    Plane p;
    p.origin = origin, p.u_axis = u, p.v_axis = v, p.width = width, p.height = height;
    p.texel = texel, p.texture = &w.textures.back(), p.tiled = tiled;
    w.planes.push_back(p);
  };
  // A vertical face from (s0, n0) to (s1, n1) (a chord on a curved street), from height y_top
  // down to y_bottom (y down).
  auto wall = [&](double s0, double n0, double s1, double n1, double y_top, double y_bottom, double texel,
                  double contrast) {
    const cv::Vec3d a = line.at(s0, n0, y_top), b = line.at(s1, n1, y_top);
    const double len = cv::norm(b - a);
    if (len < 0.05) return;
    add(a, (b - a) * (1.0 / len), ey, len, y_bottom - y_top, texel, false, contrast);
  };
  // The curved street wraps round: keep its far end within a half turn.
  const double s_max = std::abs(line.kappa) > 1e-9 ? std::min(s_end + 150.0, s_end + 0.5 * CV_PI / std::abs(line.kappa))
                                                   : s_end + 150.0;
  const double s_min = -25.0;
  // Sidewalks: raised 12 cm, from the kerb (hw - 1.8 m) to the facades, in 8 m pieces with a
  // kerb face each.
  const double kerb = hw - 1.8, curb_h = 0.12;
  for (int side : {-1, 1}) {
    for (double s = s_min; s < std::min(s_max, s_end + 80.0); s += 8.0) {
      const double s1 = s + 8.0;
      const double r_in = side * kerb, r_out = side * (hw + 1.6);
      if (std::abs(line.kappa) > 1e-9 && (1.0 - line.kappa * r_out) <= 0.05) continue;  // past the centre of a tight turn
      const cv::Vec3d a = line.at(s, r_in, h - curb_h), b = line.at(s1, r_in, h - curb_h);
      const cv::Vec3d c = line.at(s, r_out, h - curb_h);
      const double len = cv::norm(b - a), depth = cv::norm(c - a);
      add(a, (b - a) * (1.0 / len), (c - a) * (1.0 / depth), len, depth, 0.03, true, 0.6, {512, 512});
      wall(s, r_in, s1, r_in, h - curb_h, h, 0.01, 0.5);
    }
  }
  // Lane markings: white dashes 3 m long every 9 m on the centre line, 2 mm above the road.
  static const cv::Mat kWhite(8, 8, CV_8UC3, cv::Scalar(225, 225, 225));
  for (double s = s_min; s < std::min(s_max, s_end + 80.0); s += 9.0) {
    const cv::Vec3d a = line.at(s, -0.06, h - 0.002), b = line.at(s + 3.0, -0.06, h - 0.002);
    const cv::Vec3d c = line.at(s, 0.06, h - 0.002);
    Plane p;
    p.origin = a, p.u_axis = (b - a) * (1.0 / cv::norm(b - a)), p.v_axis = (c - a) * (1.0 / cv::norm(c - a));
    p.width = cv::norm(b - a), p.height = cv::norm(c - a);
    p.texel = p.width / 8, p.texture = &kWhite;
    w.planes.push_back(p);
  }
  // Facades in segments with setbacks; gaps (side streets, yards) open onto a second row.
  for (int side : {-1, 1}) {
    double s = s_min;
    while (s < s_max) {
      const double len = 6 + 12 * U(rng), height = 6 + 14 * U(rng), setback = 1.5 * U(rng) * U(rng);
      const double n = side * (hw + setback);
      if (std::abs(line.kappa) > 1e-9 && (1.0 - line.kappa * n) <= 0.05) break;
      // Pieces of 4 m or less, so the chords of a curved street stay near its arc.
      const int pieces = std::max(1, static_cast<int>(std::ceil(len / 4.0)));
      const double step = len / pieces;
      for (int k = 0; k < pieces; ++k) wall(s + k * step, n, s + (k + 1) * step, n, h - height, h, 0.03, 0.9);
      // The segment's ends, back to the second row, so a gap shows depth, not a hole.
      wall(s, n, s, side * (hw + 14), h - height, h, 0.03, 0.8);
      wall(s + len, side * (hw + 14), s + len, n, h - height, h, 0.03, 0.8);
      s += len;
      if (U(rng) < 0.35) {
        const double gap = 2 + 6 * U(rng);
        const double back = side * (hw + 10 + 4 * U(rng));
        if (!(std::abs(line.kappa) > 1e-9 && (1.0 - line.kappa * back) <= 0.05)) {
          wall(s, back, s + gap, back, h - (8 + 12 * U(rng)), h, 0.03, 0.8);
        }
        s += gap;
      }
    }
  }
  // A building across the far end of a straight street.
  if (std::abs(line.kappa) < 1e-9) {
    const double s_far = s_max;
    wall(s_far, -hw - 20, s_far, hw + 20, h - 25, h, 0.06, 0.5);
  }
  // Parked vehicles along both kerbs: boxes (four sides and a roof), cars and a few vans.
  for (int side : {-1, 1}) {
    double s = s_min + 10 * U(rng);
    const double s_stop = std::min(s_max, s_end + 60.0);
    while (s < s_stop) {
      const bool van = U(rng) < 0.2;
      const double len = van ? 5.0 + U(rng) : 3.8 + 0.9 * U(rng), width = van ? 2.0 : 1.75;
      const double height = van ? 2.1 + 0.4 * U(rng) : 1.4 + 0.15 * U(rng);
      if (U(rng) < cfg.parked_share) {
        const double n_in = side * (kerb - 0.25 - width), n_out = side * (kerb - 0.25);
        const double y_top = h - height, y_low = h - 0.25;  // 25 cm of ground clearance
        const double texel = 0.01;
        wall(s, n_in, s + len, n_in, y_top, y_low, texel, 0.9);          // street side
        wall(s, n_out, s + len, n_out, y_top, y_low, texel, 0.9);        // kerb side
        wall(s, n_in, s, n_out, y_top, y_low, texel, 0.9);               // back
        wall(s + len, n_in, s + len, n_out, y_top, y_low, texel, 0.9);   // front
        const cv::Vec3d a = line.at(s, n_in, y_top), b = line.at(s + len, n_in, y_top), c = line.at(s, n_out, y_top);
        add(a, (b - a) * (1.0 / cv::norm(b - a)), (c - a) * (1.0 / cv::norm(c - a)), cv::norm(b - a),
            cv::norm(c - a), texel, false, 0.7);                            // roof
        // Dark wheels under the body, at the street side.
        for (double ws : {s + 0.7, s + len - 1.3}) wall(ws, n_in, ws + 0.6, n_in, y_low, h, 0.01, 0.2);
      }
      s += len + 0.8 + 3 * U(rng);
    }
  }
  // Far surroundings: a hazy box around everything, so every ray hits something.
  const double far = 400, haze = cfg.far_contrast;
  const cv::Vec3d ex(1, 0, 0), ez(0, 0, 1), mid = line.point(0.5 * s_end);
  const double top = -80;
  add({mid[0] - far, h + 0.01, mid[2] - far}, ex, ez, 2 * far, 2 * far, 0.05, true, 0.8, {1024, 1024});  // ground
  add({mid[0] - far, top, mid[2] - far}, ex, ez, 2 * far, 2 * far, 0.5, true, 0.5 * haze, {512, 512});  // sky
  add({mid[0] - far, top, mid[2] + far}, ex, ey, 2 * far, h - top, 0.25, true, haze, {1024, 512});
  add({mid[0] - far, top, mid[2] - far}, ex, ey, 2 * far, h - top, 0.25, true, haze, {1024, 512});
  add({mid[0] - far, top, mid[2] - far}, ez, ey, 2 * far, h - top, 0.25, true, haze, {1024, 512});
  add({mid[0] + far, top, mid[2] - far}, ez, ey, 2 * far, h - top, 0.25, true, haze, {1024, 512});
}

/// Walkers in the view of the middle frame's camera, at cfg.walker_depth, on the sidewalks
/// (walking along) or on the road (crossing).
std::vector<Walker> build_walkers(const Scene3dConfig& cfg, const Centreline& line, const std::vector<CameraPose>& poses,
                                  const cv::Matx33d& K, std::mt19937& rng) {
  std::vector<Walker> walkers;
  if (cfg.objects == 0) return walkers;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int mid = static_cast<int>(poses.size()) / 2;
  const CameraPose& anchor = poses[static_cast<std::size_t>(mid)];
  const double hw = cfg.street_half_width, kerb = hw - 1.8, h = cfg.camera_height;
  // Arc length of the anchor camera along the centre line (its path is parallel to it).
  double s_cam = 0;
  {
    double best = 1e18;
    for (double s = -30; s < 400; s += 0.05) {
      const cv::Vec3d d = line.point(s) - anchor.centre;
      const double dd = d[0] * d[0] + d[2] * d[2];
      if (dd < best) best = dd, s_cam = s;
    }
  }
  for (int i = 0; i < cfg.objects; ++i) {
    Walker wk;
    wk.label = i + 1;
    wk.t_mid = mid;
    const bool along = U(rng) < cfg.along_share;
    wk.width = 0.42 + 0.18 * U(rng);
    wk.height = 1.55 + 0.35 * U(rng);
    const double speed = (cfg.walker_speed[0] + (cfg.walker_speed[1] - cfg.walker_speed[0]) * U(rng)) / cfg.fps;
    const double sign = U(rng) < 0.5 ? -1.0 : 1.0;
    // Rejection sampling of a place in the street that the anchor camera sees at the wanted depth.
    for (int attempt = 0; attempt < 400; ++attempt) {
      const double z = cfg.walker_depth[0] + (cfg.walker_depth[1] - cfg.walker_depth[0]) * U(rng);
      const double u = (0.1 + 0.8 * U(rng)) * (cfg.size.width - 1);
      const cv::Vec3d X_cam((u - K(0, 2)) / K(0, 0) * z, 0, z);
      const cv::Vec3d X = anchor.R_world_cam * X_cam + anchor.centre;
      // Its street coordinates (s, n): search s near the camera's.
      double s_best = s_cam, best = 1e18;
      for (double s = s_cam - 40; s < s_cam + 220; s += 0.1) {
        const cv::Vec3d d = line.point(s) - X;
        const double along_dist = std::abs(d[0] * line.tangent(s)[0] + d[2] * line.tangent(s)[2]);
        if (along_dist < best) best = along_dist, s_best = s;
      }
      const cv::Vec3d d = X - line.point(s_best);
      const double n = d[0] * line.right(s_best)[0] + d[2] * line.right(s_best)[2];
      const double an = std::abs(n);
      const bool ok = along ? (an > kerb + 0.3 && an < hw - 0.3) : (an < kerb - 0.3);
      if (!ok && attempt < 399) continue;
      const double ground = along ? h - 0.12 : h;
      wk.foot_mid = {X[0], ground, X[2]};
      wk.velocity = (along ? line.tangent(s_best) : line.right(s_best)) * (sign * speed);
      break;
    }
    // The billboard faces the anchor camera.
    cv::Vec3d ray = wk.foot_mid - anchor.centre;
    ray[1] = 0;
    ray *= 1.0 / std::max(1e-9, cv::norm(ray));
    wk.facing_u = {ray[2], 0, -ray[0]};
    const int tw = 48, th = static_cast<int>(tw * wk.height / wk.width);
    wk.texture = make_texture(cv::Size(tw, th), rng, 0.9, U(rng) < 0.4);
    wk.head_texture = make_texture(cv::Size(16, 16), rng, 0.6, false);
    walkers.push_back(std::move(wk));
  }
  return walkers;
}

/// The walker's two planes (body, head) at frame index t (0-based).
std::array<Plane, 2> walker_planes(const Walker& wk, double t) {
  const cv::Vec3d foot = wk.foot_mid + wk.velocity * (t - wk.t_mid);
  const cv::Vec3d ey(0, 1, 0);
  const double body = 0.87 * wk.height, head_w = 0.4 * wk.width;
  std::array<Plane, 2> p;
  p[0].origin = foot - wk.facing_u * (wk.width / 2) - ey * body;
  p[0].u_axis = wk.facing_u, p[0].v_axis = ey;
  p[0].width = wk.width, p[0].height = body;
  p[0].texel = wk.width / wk.texture.cols, p[0].texture = &wk.texture;
  p[0].label = wk.label;
  p[1].origin = foot - wk.facing_u * (head_w / 2) - ey * wk.height;
  p[1].u_axis = wk.facing_u, p[1].v_axis = ey;
  p[1].width = head_w, p[1].height = wk.height - body;
  p[1].texel = head_w / wk.head_texture.cols, p[1].texture = &wk.head_texture;
  p[1].label = wk.label;
  return p;
}

/// Pixels the walker would cover inside the image if nothing hid it (its body and head quads
/// clipped to the image; 0 when any corner is behind the camera).
double walker_image_area(const Walker& wk, double t, const CameraPose& pose, const cv::Matx33d& K, cv::Size size) {
  const cv::Matx33d R_cam_world = pose.R_world_cam.t();
  const std::vector<cv::Point2f> image{{-0.5f, -0.5f},
                                       {size.width - 0.5f, -0.5f},
                                       {size.width - 0.5f, size.height - 0.5f},
                                       {-0.5f, size.height - 0.5f}};
  double area = 0;
  for (const Plane& p : walker_planes(wk, t)) {
    std::vector<cv::Point2f> quad;
    for (const cv::Vec3d& X : {p.origin, p.origin + p.u_axis * p.width, p.origin + p.u_axis * p.width + p.v_axis * p.height,
                               p.origin + p.v_axis * p.height}) {
      const cv::Vec3d x = K * (R_cam_world * (X - pose.centre));
      if (x[2] <= 0.05) return 0.0;
      quad.emplace_back(static_cast<float>(x[0] / x[2]), static_cast<float>(x[1] / x[2]));
    }
    // One orientation for both polygons (the image's has a positive signed area).
    if (cv::contourArea(quad, true) < 0) std::reverse(quad.begin(), quad.end());
    std::vector<cv::Point2f> inside;
    area += cv::intersectConvexConvex(quad, image, inside, true);
  }
  return area;
}
}  // namespace

Scene3dSequence generate_scene3d(const Scene3dConfig& cfg) {
  validate(cfg);
  Scene3dSequence seq;
  const double f = (cfg.size.width / 2.0) / std::tan(cfg.fov_deg * kDeg / 2.0);
  seq.K = cv::Matx33d(f, 0, (cfg.size.width - 1) / 2.0, 0, f, (cfg.size.height - 1) / 2.0, 0, 0, 1);
  std::mt19937 rng(cfg.seed);
  seq.poses = camera_path(cfg);
  World world;
  std::vector<Object> objects;
  std::vector<Walker> walkers;
  if (cfg.layout == SceneLayout::Street) {
    const Centreline line = street_centreline(cfg);
    build_street(cfg, line, cfg.speed * cfg.frames, world, rng);
    walkers = build_walkers(cfg, line, seq.poses, seq.K, rng);
  } else {
    world = build_world(cfg, rng);
    objects = build_objects(cfg, seq.K, rng);
  }
  if (cfg.stereo) seq.stereo_baseline = cfg.stereo_baseline;

  // Render at `supersample` times the resolution and average down (INTER_AREA): a camera
  // integrates over each pixel, and without it far textures alias into corners that jump.
  const int ss = cfg.supersample;
  const cv::Size big(cfg.size.width * ss, cfg.size.height * ss);
  // Pixel centres: x_big = ss * x + (ss - 1) / 2.
  const cv::Matx33d S(ss, 0, (ss - 1) / 2.0, 0, ss, (ss - 1) / 2.0, 0, 0, 1);
  const cv::Matx33d K_big = S * seq.K;
  View view;
  view.color.create(big, CV_8UC3);
  view.invz.create(big, CV_32F);
  view.label.create(big, CV_8U);
  cv::Mat color(cfg.size, CV_8UC3), invz(cfg.size, CV_32F), label(cfg.size, CV_8U);
  cv::Mat noise(cfg.size, CV_16SC3);
  cv::RNG noise_rng(cfg.seed * 7919u + 17u);
  const double image_area = static_cast<double>(cfg.size.area());

  auto render = [&](const CameraPose& pose, const CameraPose& anchor, int t, Frame& frame) {
    view.color.setTo(cv::Scalar::all(0));
    view.invz.setTo(0);
    view.label.setTo(0);
    for (const auto& pl : world.planes) render_plane(pl, K_big, pose, view);
    for (const auto& o : objects) render_plane(object_plane(o, t, anchor), K_big, pose, view);
    for (const auto& wk : walkers) {
      for (const Plane& p : walker_planes(wk, t)) render_plane(p, K_big, pose, view);
    }
    if (ss > 1) {
      cv::resize(view.color, color, cfg.size, 0, 0, cv::INTER_AREA);
      // The mean inverse depth of a pixel is its centre's when the pixel lies on one plane.
      cv::resize(view.invz, invz, cfg.size, 0, 0, cv::INTER_AREA);
      for (int y = 0; y < cfg.size.height; ++y) {
        const uchar* src = view.label.ptr<uchar>(y * ss + ss / 2);
        uchar* dst = label.ptr<uchar>(y);
        for (int x = 0; x < cfg.size.width; ++x) dst[x] = src[x * ss + ss / 2];
      }
    } else {
      view.color.copyTo(color);
      view.invz.copyTo(invz);
      view.label.copyTo(label);
    }
    if (cfg.noise_sigma > 0) {
      noise_rng.fill(noise, cv::RNG::NORMAL, 0, cfg.noise_sigma);
      cv::add(color, noise, frame.color, cv::noArray(), CV_8UC3);
    } else {
      color.copyTo(frame.color);
    }
    cv::cvtColor(frame.color, frame.gray, cv::COLOR_BGR2GRAY);
  };

  for (int t = 0; t < cfg.frames; ++t) {
    const CameraPose& pose = seq.poses[static_cast<std::size_t>(t)];
    Frame frame;
    frame.index = t + 1;
    frame.timestamp = frame.index / cfg.fps;
    frame.source = fmt::format("scene3d:{}:{}", to_string(cfg.path), frame.index);
    render(pose, pose, t, frame);
    seq.frames.push_back(frame);
    seq.labels.push_back(label.clone());
    cv::Mat mask = label > 0;
    seq.coverage.push_back(cv::countNonZero(mask) / image_area);
    seq.masks.push_back(mask);
    if (cfg.keep_depth) {
      cv::Mat depth(cfg.size, CV_32F);
      cv::divide(1.0, invz, depth);  // 1/0 -> 0 in OpenCV
      seq.depth.push_back(depth);
    }
    // Visible box of each object.
    std::vector<std::array<int, 5>> ext(objects.size() + walkers.size() + 1, {INT32_MAX, INT32_MAX, -1, -1, 0});
    for (int y = 0; y < cfg.size.height; ++y) {
      const uchar* lb = label.ptr<uchar>(y);
      for (int x = 0; x < cfg.size.width; ++x) {
        if (!lb[x]) continue;
        auto& e = ext[lb[x]];
        e[0] = std::min(e[0], x), e[1] = std::min(e[1], y), e[2] = std::max(e[2], x), e[3] = std::max(e[3], y);
        ++e[4];
      }
    }
    for (std::size_t k = 1; k < ext.size(); ++k) {
      const auto& e = ext[k];
      double confidence = 1.0;
      if (walkers.empty()) {
        if (e[4] < 50) continue;  // (almost) hidden or out of view
      } else {
        // Walkers: at least 12 pixels at 320x240 (scaled with the image area); one with less
        // than a quarter of its body in view (behind a parked car, at the border) is an ignore
        // region (MOT ground truth's flag 0): finding it is neither a hit nor a false alarm.
        if (e[4] < 12.0 * image_area / (320.0 * 240.0)) continue;
        const double unoccluded = walker_image_area(walkers[k - 1], t, pose, seq.K, cfg.size);
        if (e[4] < 0.25 * unoccluded) confidence = 0.0;
      }
      BoxRecord r;
      r.frame = frame.index;
      r.id = static_cast<int>(k);
      r.box = cv::Rect2d(e[0], e[1], e[2] - e[0] + 1, e[3] - e[1] + 1);
      r.confidence = confidence;
      r.object_class = 1;
      seq.ground_truth.push_back(r);
    }
    if (cfg.stereo) {
      CameraPose right = pose;
      right.centre = pose.centre + pose.R_world_cam * cv::Vec3d(cfg.stereo_baseline, 0, 0);
      Frame rf;
      rf.index = frame.index;
      rf.timestamp = frame.timestamp;
      rf.source = frame.source + ":right";
      render(right, pose, t, rf);
      seq.right.push_back(rf);
    }
  }

  // IMU: exact relative motion, then noise and bias as configured.
  std::mt19937 imu_rng(cfg.seed * 104729u + 3u);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int t = 1; t < cfg.frames; ++t) {
    const CameraPose& a = seq.poses[static_cast<std::size_t>(t - 1)];
    const CameraPose& b = seq.poses[static_cast<std::size_t>(t)];
    const cv::Matx33d R_cur_prev = b.R_world_cam.t() * a.R_world_cam;
    const cv::Vec3d t_cur_prev = b.R_world_cam.t() * (a.centre - b.centre);
    ImuSample s;
    s.frame = t + 1;
    s.q_cur_prev = matrix_to_quaternion(R_cur_prev);
    s.t_cur_prev = t_cur_prev;
    seq.imu_true.push_back(s);
    cv::Vec3d rerr, terr;
    for (int i = 0; i < 3; ++i) {
      rerr[i] = (cfg.imu_rotation_bias_deg[i] + cfg.imu_rotation_noise_deg * N(imu_rng)) * kDeg;
      terr[i] = cfg.imu_translation_bias[i] + cfg.imu_translation_noise * N(imu_rng);
    }
    s.q_cur_prev = matrix_to_quaternion(rotation_from_vector(rerr) * R_cur_prev);
    s.t_cur_prev = t_cur_prev + terr;
    seq.imu.push_back(s);
  }
  return seq;
}

std::optional<cv::Point2d> static_motion(const Scene3dSequence& seq, int frame, cv::Point2d p) {
  const int k = frame - 1;  // index of the current frame
  if (k < 1 || k >= static_cast<int>(seq.frames.size()) || seq.depth.size() != seq.frames.size()) {
    return std::nullopt;
  }
  const cv::Mat& depth = seq.depth[static_cast<std::size_t>(k - 1)];
  const cv::Mat& label = seq.labels[static_cast<std::size_t>(k - 1)];
  const int x = cvRound(p.x), y = cvRound(p.y);
  if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows || label.at<uchar>(y, x) != 0) return std::nullopt;
  double z = depth.at<float>(y, x);
  // Inverse depth is affine within a plane: interpolate it bilinearly when the four
  // neighbours agree (same plane), else take the nearest pixel's.
  const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
  if (x0 >= 0 && y0 >= 0 && x0 + 1 < depth.cols && y0 + 1 < depth.rows) {
    const double z00 = depth.at<float>(y0, x0), z01 = depth.at<float>(y0, x0 + 1);
    const double z10 = depth.at<float>(y0 + 1, x0), z11 = depth.at<float>(y0 + 1, x0 + 1);
    const double lo = std::min({z00, z01, z10, z11}), hi = std::max({z00, z01, z10, z11});
    if (lo > 0 && hi < lo * 1.05) {
      const double ax = p.x - x0, ay = p.y - y0;
      const double w = (1 - ay) * ((1 - ax) / z00 + ax / z01) + ay * ((1 - ax) / z10 + ax / z11);
      z = 1.0 / w;
    }
  }
  if (!(z > 0)) return std::nullopt;
  const CameraPose& a = seq.poses[static_cast<std::size_t>(k - 1)];
  const CameraPose& b = seq.poses[static_cast<std::size_t>(k)];
  const cv::Vec3d ray = seq.K.inv() * cv::Vec3d(p.x, p.y, 1.0);
  const cv::Vec3d X_world = a.R_world_cam * (ray * z) + a.centre;
  const cv::Vec3d X_cur = b.R_world_cam.t() * (X_world - b.centre);
  if (X_cur[2] <= 1e-6) return std::nullopt;
  const cv::Vec3d q = seq.K * X_cur;
  return cv::Point2d(q[0] / q[2], q[1] / q[2]);
}

namespace {

std::string frame_name(int index) { return fmt::format("frame_{:06d}.png", index); }

void write_image(const std::filesystem::path& path, const cv::Mat& image) {
  if (!try_imwrite(path, image)) throw InputError(fmt::format("{}: cannot write the image", path.string()));
}

}  // namespace

StereoCalib stereo_calib(const Scene3dSequence& seq) {
  StereoCalib calib;
  calib.K = seq.K;
  calib.baseline = seq.stereo_baseline;
  calib.image_size = seq.frames.empty() ? cv::Size() : seq.frames.front().size();
  return calib;
}

cv::Mat stereo_disparity(const Scene3dSequence& seq, int frame) {
  const auto i = static_cast<std::size_t>(frame - 1);
  if (frame < 1 || seq.right.empty() || !(seq.stereo_baseline > 0) || i >= seq.depth.size()) return {};
  const cv::Mat& depth = seq.depth[i];
  cv::Mat d(depth.size(), CV_32F);
  const double fb = seq.K(0, 0) * seq.stereo_baseline;
  for (int y = 0; y < depth.rows; ++y) {
    const float* z = depth.ptr<float>(y);
    float* out = d.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) out[x] = z[x] > 0 ? static_cast<float>(fb / z[x]) : 0.0f;
  }
  return d;
}

void write_scene3d(const Scene3dSequence& seq, const std::filesystem::path& outdir) {
  std::error_code ec;
  std::filesystem::create_directories(outdir / "masks", ec);
  if (ec) throw InputError(fmt::format("{}: cannot create the folder: {}", outdir.string(), ec.message()));
  const bool stereo = !seq.right.empty();
  const bool gt_disparity = stereo && seq.depth.size() == seq.frames.size();
  if (stereo) std::filesystem::create_directories(outdir / "right", ec);
  if (gt_disparity) std::filesystem::create_directories(outdir / "disparity", ec);
  for (std::size_t i = 0; i < seq.frames.size(); ++i) {
    write_image(outdir / frame_name(seq.frames[i].index), seq.frames[i].color);
    write_image(outdir / "masks" / frame_name(seq.frames[i].index), seq.masks[i]);
    if (i < seq.right.size()) write_image(outdir / "right" / frame_name(seq.right[i].index), seq.right[i].color);
    if (gt_disparity) {
      write_disparity_png(stereo_disparity(seq, seq.frames[i].index), outdir / "disparity" / frame_name(seq.frames[i].index));
    }
  }
  if (stereo) {
    write_stereo_calib(stereo_calib(seq), outdir / "calib.yaml");
  }
  write_ground_truth(outdir / "gt.txt", seq.ground_truth);
  write_camera_gt_csv(seq.poses, outdir / "camera_gt.csv");
  write_intrinsics(seq.K, seq.frames.empty() ? cv::Size() : seq.frames.front().size(), outdir / "K.yaml");
  write_imu_csv(seq.imu, outdir / "imu.csv");
}

}  // namespace egotrack
