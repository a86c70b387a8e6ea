#include "egotrack/synthetic/planar_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"

namespace egotrack {

void validate(const SynthConfig& c) {
  auto fail = [](const std::string& msg) { throw ConfigError(msg); };
  if (c.frames < 2) fail(fmt::format("synth.frames ({}) must be at least 2", c.frames));
  if (c.frames > 100000) fail(fmt::format("synth.frames ({}) must be at most 100000", c.frames));
  if (c.objects < 0 || c.objects > 64)
    fail(fmt::format("synth.objects ({}) must be in [0, 64]", c.objects));
  if (c.size.width < 32 || c.size.width > 4096 || c.size.height < 32 || c.size.height > 4096)
    fail(fmt::format("synth.size ({}x{}) must have each side in [32, 4096]", c.size.width,
                     c.size.height));
  if (!(c.noise_sigma >= 0.0 && c.noise_sigma <= 64.0))
    fail(fmt::format("synth.noise_sigma ({}) must be in [0, 64]", c.noise_sigma));
  if (!(c.object_size_min > 0.0 && c.object_size_min <= c.object_size_max))
    fail(fmt::format("synth.object_size_min ({}) must be > 0 and <= synth.object_size_max ({})",
                     c.object_size_min, c.object_size_max));
  if (!(c.object_size_max <= 0.5))
    fail(fmt::format("synth.object_size_max ({}) must be at most 0.5", c.object_size_max));
  if (!(c.object_speed_min >= 0.0 && c.object_speed_min <= c.object_speed_max))
    fail(fmt::format("synth.object_speed_min ({}) must be >= 0 and <= synth.object_speed_max ({})",
                     c.object_speed_min, c.object_speed_max));
  if (!(c.object_speed_max <= 64.0))
    fail(fmt::format("synth.object_speed_max ({}) must be at most 64", c.object_speed_max));
  if (!(c.object_turn_max >= 0.0 && c.object_turn_max <= 10.0))
    fail(fmt::format("synth.object_turn_max ({}) must be in [0, 10]", c.object_turn_max));
  if (!(c.camera_speed >= 0.0 && c.camera_speed <= 5.0))
    fail(fmt::format("synth.camera_speed ({}) must be in [0, 5]", c.camera_speed));
  if (!(c.object_contrast >= 0.0 && c.object_contrast <= 1.0))
    fail(fmt::format("synth.object_contrast ({}) must be in [0, 1]", c.object_contrast));
  if (!(c.background_contrast > 0.0 && c.background_contrast <= 1.0))
    fail(fmt::format("synth.background_contrast ({}) must be in (0, 1]", c.background_contrast));
}

namespace {

using Mat3 = cv::Matx33d;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
// GT rows of objects with less than this share in view are ignore rows (conf 0): a detector
// that finds the sliver is neither right nor wrong there (MOTChallenge / TrackEval convention).
constexpr double kMinVisible = 0.3;

// Independent random streams per aspect, so that e.g. objects = 0 renders the very same
// background, camera and noise as objects = 3 (the tests compare the two).
cv::RNG stream(unsigned seed, unsigned which) {
  return cv::RNG(0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(seed) + 1) + which * 0x632BE59BD9B4E019ULL);
}

cv::Point2d apply(const Mat3& H, cv::Point2d p) {
  const double w = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  return {(H(0, 0) * p.x + H(0, 1) * p.y + H(0, 2)) / w, (H(1, 0) * p.x + H(1, 1) * p.y + H(1, 2)) / w};
}

Mat3 translation(double tx, double ty) { return {1, 0, tx, 0, 1, ty, 0, 0, 1}; }

// Canvas -> frame: p_f = s R(theta) (p_c - c) + fc.
Mat3 similarity(double s, double theta, cv::Point2d c, cv::Point2d fc) {
  const double a = s * std::cos(theta), b = s * std::sin(theta);
  return {a, -b, fc.x - a * c.x + b * c.y, b, a, fc.y - b * c.x - a * c.y, 0, 0, 1};
}

// sqrt |det J| of the projective map at p: how many frame pixels one canvas unit covers.
double local_scale(const Mat3& H, cv::Point2d p) {
  const double w = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  const cv::Point2d q = apply(H, p);
  const double j00 = (H(0, 0) - q.x * H(2, 0)) / w, j01 = (H(0, 1) - q.x * H(2, 1)) / w;
  const double j10 = (H(1, 0) - q.y * H(2, 0)) / w, j11 = (H(1, 1) - q.y * H(2, 1)) / w;
  return std::sqrt(std::abs(j00 * j11 - j01 * j10));
}

// Smooth bounded oscillation starting at 0: amp * (sin(w t + phi) - sin(phi)).
double osc(double amp, double omega, double phi, double t) {
  return amp * (std::sin(omega * t + phi) - std::sin(phi));
}

struct CameraPath {
  std::vector<Mat3> G;  // canvas (world) -> frame, before the canvas offset
  bool perspective = false;
};

CameraPath similarity_path(const SynthConfig& cfg, cv::RNG& rng) {
  const int n = cfg.frames;
  const double cs = cfg.camera_speed;
  const cv::Point2d fc((cfg.size.width - 1) * 0.5, (cfg.size.height - 1) * 0.5);
  auto period = [&](double lo, double hi) { return 2 * kPi / rng.uniform(lo, hi); };
  auto phase = [&] { return rng.uniform(0.0, 2 * kPi); };
  auto sign = [&] { return rng.uniform(0, 2) ? 1.0 : -1.0; };

  // Pan (Lissajous, bounded however long the sequence), zoom and rotation amplitudes given
  // as their peak per-frame rates.
  double pan_vx = 0, pan_vy = 0, zoom_rate = 0, rot_rate = 0, jitter = 0, rot_jitter = 0;
  double spin = 0;  // constant rotation rate (rotate: the camera always turns)
  switch (cfg.camera) {
    case CameraMotion::Pan: pan_vx = rng.uniform(2.0, 3.5); pan_vy = rng.uniform(1.0, 2.5); break;
    case CameraMotion::Zoom: pan_vx = 0.5; pan_vy = 0.4; zoom_rate = 0.015; break;
    case CameraMotion::Rotate: pan_vx = 0.3; pan_vy = 0.3; rot_rate = 0.3 * kDeg; spin = 0.6 * kDeg; break;
    case CameraMotion::Shake: pan_vx = 0.6; pan_vy = 0.4; jitter = 1.0; rot_jitter = 0.2 * kDeg; break;
    case CameraMotion::Mixed:
      pan_vx = rng.uniform(1.5, 2.5); pan_vy = rng.uniform(0.8, 1.6);
      zoom_rate = 0.008; rot_rate = 0.5 * kDeg; break;
    case CameraMotion::Forward:
    case CameraMotion::Jump: break;
  }
  const double wx = period(90, 150), wy = period(70, 130), wz = period(70, 110), wr = period(90, 140);
  const double px = phase(), py = phase(), pz = phase(), pr = phase();
  const double ax = sign() * pan_vx * cs / wx, ay = sign() * pan_vy * cs / wy;
  const double az = sign() * zoom_rate * cs / wz, ar = sign() * rot_rate * cs / wr;
  const double spin_rate = sign() * spin * cs;

  CameraPath path;
  path.G.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i;
    cv::Point2d c(osc(ax, wx, px, t), osc(ay, wy, py, t));
    double theta = osc(ar, wr, pr, t) + spin_rate * t;
    if (jitter > 0 && i > 0) {
      c.x += std::clamp(rng.gaussian(jitter), -1.8 * jitter, 1.8 * jitter) * cs;
      c.y += std::clamp(rng.gaussian(jitter), -1.8 * jitter, 1.8 * jitter) * cs;
      theta += std::clamp(rng.gaussian(rot_jitter), -2 * rot_jitter, 2 * rot_jitter) * cs;
    }
    const double s = std::exp(osc(az, wz, pz, t));
    // World coordinates: the world origin is the centre of frame 1.
    path.G.push_back(similarity(s, theta, c, fc));
  }
  return path;
}

// Big steps: each frame the view centre moves 20-40 px (times camera_speed) in a random
// direction, turns by up to +-10 degrees and zooms by up to +-1 %. Headings point back
// towards the start once the centre is farther than half the frame's smaller side, and the
// turn back towards 0 once the angle exceeds 30 degrees, so the canvas stays bounded.
CameraPath jump_path(const SynthConfig& cfg, cv::RNG& rng) {
  const double cs = cfg.camera_speed;
  const cv::Point2d fc((cfg.size.width - 1) * 0.5, (cfg.size.height - 1) * 0.5);
  const double reach = 0.5 * std::min(cfg.size.width, cfg.size.height);
  cv::Point2d c(0, 0);
  double theta = 0, zoom = 0;
  CameraPath path;
  path.G.reserve(static_cast<std::size_t>(cfg.frames));
  for (int i = 0; i < cfg.frames; ++i) {
    if (i > 0) {
      const double step = rng.uniform(20.0, 40.0) * cs;
      double heading = rng.uniform(0.0, 2 * kPi);
      if (std::hypot(c.x, c.y) > reach) heading = std::atan2(-c.y, -c.x) + rng.uniform(-kPi / 3, kPi / 3);
      c += step * cv::Point2d(std::cos(heading), std::sin(heading));
      double turn = rng.uniform(-10.0, 10.0) * kDeg * cs;
      if (std::abs(theta + turn) > 30.0 * kDeg) turn = -turn;
      theta += turn;
      double dz = rng.uniform(-0.01, 0.01) * cs;
      if (std::abs(zoom + dz) > 0.1) dz = -dz;
      zoom += dz;
    }
    path.G.push_back(similarity(std::exp(zoom), theta, c, fc));
  }
  return path;
}

// The background photo, scaled to cover `size` (aspect kept, centre crop). Throws InputError
// naming the file when it cannot be read.
cv::Mat photo_canvas(const std::filesystem::path& file, cv::Size size) {
  const cv::Mat photo = cv::imread(file.string(), cv::IMREAD_COLOR);
  if (photo.empty()) throw InputError(fmt::format("{}: cannot read the background image", file.string()));
  const double scale = std::max(static_cast<double>(size.width) / photo.cols, static_cast<double>(size.height) / photo.rows);
  cv::Mat scaled;
  const cv::Size to(std::max(size.width, static_cast<int>(std::ceil(photo.cols * scale))),
                    std::max(size.height, static_cast<int>(std::ceil(photo.rows * scale))));
  cv::resize(photo, scaled, to, 0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_CUBIC);
  return scaled(cv::Rect((to.width - size.width) / 2, (to.height - size.height) / 2, size.width, size.height)).clone();
}

// A pinhole camera moving towards ONE slanted textured plane. Plane coordinates (u, v) are
// texture pixels; X(u, v) = P0 + u s e1 + v s e2. Frame i sees it through
// G_i = K R_i [s e1 | s e2 | P0 - C_i], an exact homography, so frame-to-frame maps are too.
CameraPath forward_path(const SynthConfig& cfg, cv::RNG& rng) {
  const int n = cfg.frames;
  const double cs = cfg.camera_speed;
  const double W = cfg.size.width, Hh = cfg.size.height;
  const double f = 0.75 * W;  // ~67 degree horizontal field of view: strong perspective
  const Mat3 K(f, 0, (W - 1) * 0.5, 0, f, (Hh - 1) * 0.5, 0, 0, 1);
  const double alpha = rng.uniform(35.0, 42.0) * kDeg * (rng.uniform(0, 2) ? 1.0 : -1.0);
  // Two texels per pixel at the centre of frame 1, so the texture stays sharp as we approach.
  const double z0 = 10.0, s = 0.5 * z0 / f;
  const cv::Vec3d e1(1, 0, 0), e2(0, std::cos(alpha), -std::sin(alpha)), p0(0, 0, z0);
  // Approach: the centre depth shrinks by k per frame (constant zoom rate, <= 1.2%), capped
  // so a long sequence never gets closer than 60% of the start distance.
  const double k = std::min(0.012 * cs, 1.0 - std::pow(0.6, 1.0 / std::max(1, n - 1)));
  const double sway_w = 2 * kPi / rng.uniform(80.0, 120.0), sway_p = rng.uniform(0.0, 2 * kPi);
  const double sway_a = z0 / f * cs / sway_w;  // peak sideways speed ~1 px per frame at depth z0
  const double yaw_w = 2 * kPi / rng.uniform(100.0, 140.0), yaw_p = rng.uniform(0.0, 2 * kPi);
  const double yaw_a = 0.15 * kDeg * cs / yaw_w;  // peak 0.15 degree per frame
  CameraPath path;
  path.perspective = true;
  path.G.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double depth = z0 * std::pow(1.0 - k, i);
    const cv::Vec3d C(osc(sway_a, sway_w, sway_p, i), 0.0, z0 - depth);
    const double yaw = osc(yaw_a, yaw_w, yaw_p, i);
    const Mat3 R(std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw));
    const cv::Vec3d c1 = s * e1, c2 = s * e2, c3 = p0 - C;
    const Mat3 P(c1[0], c2[0], c3[0], c1[1], c2[1], c3[1], c1[2], c2[2], c3[2]);
    Mat3 G = K * R * P;
    G *= 1.0 / G(2, 2);
    path.G.push_back(G);
  }
  return path;
}

// Multi-octave value noise plus random shapes and lines (corners everywhere, not periodic).
cv::Mat make_texture(cv::Size size, cv::RNG& rng, double blur_sigma, double shape_scale) {
  cv::Mat lum(size, CV_32F, cv::Scalar(0)), chroma(size, CV_32FC3, cv::Scalar::all(0));
  cv::Mat grid, up;
  double total = 0;
  for (int cell : {96, 48, 24, 12, 6, 3}) {
    const int gw = size.width / cell + 2, gh = size.height / cell + 2;
    grid.create(gh, gw, CV_32F);
    rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
    cv::resize(grid, up, cv::Size(gw * cell, gh * cell), 0, 0, cv::INTER_CUBIC);
    const double amp = std::pow(cell / 96.0, 0.45);
    cv::scaleAdd(up(cv::Rect(0, 0, size.width, size.height)), amp, lum, lum);
    total += amp;
    if (cell >= 24) {
      grid.create(gh, gw, CV_32FC3);
      rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
      cv::resize(grid, up, cv::Size(gw * cell, gh * cell), 0, 0, cv::INTER_CUBIC);
      cv::scaleAdd(up(cv::Rect(0, 0, size.width, size.height)), 0.35 * amp, chroma, chroma);
    }
  }
  // lum ~ [-total, total] but concentrated: map to grey ~ 128 +- 75.
  cv::Mat bgr;
  {
    std::array<cv::Mat, 3> ch;
    cv::split(chroma, ch.data());
    for (auto& c : ch) c = (lum + c) * (110.0 / total) + 128.0;
    cv::merge(ch.data(), 3, bgr);
  }
  cv::Mat tex;
  bgr.convertTo(tex, CV_8UC3);
  const int shapes = std::max(20, static_cast<int>(size.area() / (500 * shape_scale * shape_scale)));
  auto sc = [&](int v) { return std::max(1, static_cast<int>(std::lround(v * shape_scale))); };
  for (int k = 0; k < shapes; ++k) {
    const cv::Point p(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const bool dark = rng.uniform(0, 2) == 0;
    const int base = dark ? rng.uniform(10, 80) : rng.uniform(170, 250);
    const cv::Scalar col(std::clamp(base + rng.uniform(-40, 41), 0, 255),
                         std::clamp(base + rng.uniform(-40, 41), 0, 255),
                         std::clamp(base + rng.uniform(-40, 41), 0, 255));
    switch (rng.uniform(0, 4)) {
      case 0: cv::circle(tex, p, sc(rng.uniform(2, 10)), col, cv::FILLED, cv::LINE_AA); break;
      case 1: {
        const auto sf = static_cast<float>(shape_scale);
        const cv::RotatedRect r(p, cv::Size2f(sf * rng.uniform(3.f, 22.f), sf * rng.uniform(3.f, 22.f)),
                                rng.uniform(0.f, 180.f));
        std::array<cv::Point2f, 4> c;
        r.points(c.data());
        std::array<cv::Point, 4> ci;
        for (int j = 0; j < 4; ++j) ci[j] = c[j];
        cv::fillConvexPoly(tex, ci.data(), 4, col, cv::LINE_AA);
        break;
      }
      case 2: {
        const double a = rng.uniform(0.0, kPi), l = shape_scale * rng.uniform(6.0, 40.0);
        const cv::Point q(p.x + static_cast<int>(l * std::cos(a)), p.y + static_cast<int>(l * std::sin(a)));
        cv::line(tex, p, q, col, sc(rng.uniform(1, 3)), cv::LINE_AA);
        break;
      }
      default: {
        std::array<cv::Point, 3> t{p, p + cv::Point(sc(rng.uniform(-14, 15)), sc(rng.uniform(-14, 15))),
                                   p + cv::Point(sc(rng.uniform(-14, 15)), sc(rng.uniform(-14, 15)))};
        cv::fillConvexPoly(tex, t.data(), 3, col, cv::LINE_AA);
      }
    }
  }
  if (blur_sigma > 0) cv::GaussianBlur(tex, tex, cv::Size(), blur_sigma);
  return tex;
}

// An object's own texture (distinct colour and pattern) and its alpha mask, 1 px transparent
// border so the warped edge is anti-aliased.
struct ObjectLook {
  cv::Mat patch;  // CV_8UC3
  cv::Mat mask;   // CV_8UC1, 0..255
  double mask_area = 0;  // sum(mask) / 255
};

ObjectLook make_object(cv::Size2d size, double contrast, cv::RNG& rng) {
  const int w = std::max(3, static_cast<int>(std::ceil(size.width))) + 2;
  const int h = std::max(3, static_cast<int>(std::ceil(size.height))) + 2;
  ObjectLook look;
  cv::Mat own(h, w, CV_32FC3);
  // Strong, saturated base colour, dark or bright (contrast to the mid-grey background).
  const bool bright = rng.uniform(0, 2) == 0;
  const double lum = bright ? rng.uniform(175.0, 225.0) : rng.uniform(30.0, 80.0);
  const cv::Vec3f base(static_cast<float>(lum + rng.uniform(-60.0, 60.0)),
                       static_cast<float>(lum + rng.uniform(-60.0, 60.0)),
                       static_cast<float>(lum + rng.uniform(-60.0, 60.0)));
  // Pattern: oriented stripes or a checkerboard, plus fine noise.
  const double period = rng.uniform(4.0, 10.0), angle = rng.uniform(0.0, kPi);
  const bool checker = rng.uniform(0, 2) == 0;
  const double ca = std::cos(angle), sa = std::sin(angle), amp = rng.uniform(25.0, 45.0);
  for (int y = 0; y < h; ++y) {
    auto* row = own.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const double u = (ca * x + sa * y) / period, v = (-sa * x + ca * y) / period;
      const double pat = checker ? ((static_cast<int>(std::floor(u)) + static_cast<int>(std::floor(v))) & 1 ? 1.0 : -1.0)
                                 : std::sin(2 * kPi * u);
      const float d = static_cast<float>(amp * pat + rng.gaussian(8.0));
      row[x] = base + cv::Vec3f(d, d, d);
    }
  }
  // Low contrast: mix towards background-like statistics (mid-grey value noise).
  if (contrast < 1.0) {
    cv::Mat bg(h, w, CV_32FC3);
    rng.fill(bg, cv::RNG::NORMAL, 128.0, 40.0);
    cv::GaussianBlur(bg, bg, cv::Size(), 1.5);
    cv::addWeighted(own, contrast, bg, 1.0 - contrast, 0.0, own);
  }
  own.convertTo(look.patch, CV_8UC3);
  look.mask = cv::Mat::zeros(h, w, CV_8U);
  const cv::Point2f c((w - 1) * 0.5f, (h - 1) * 0.5f);
  if (rng.uniform(0, 2) == 0) {
    cv::ellipse(look.mask, cv::RotatedRect(c, cv::Size2f(w - 2.f, h - 2.f), 0.f), cv::Scalar(255),
                cv::FILLED, cv::LINE_AA);
  } else {
    cv::rectangle(look.mask, cv::Rect(1, 1, w - 2, h - 2), cv::Scalar(255), cv::FILLED);
  }
  look.mask_area = cv::sum(look.mask)[0] / 255.0;
  return look;
}

enum class Role { Enter, Leave, Cross, Stay };

// An object moves at constant speed along a circular arc (constant turn rate; a straight
// line when turn = 0), in canvas coordinates: through `at` at frame index `ref`.
struct ObjectPlan {
  cv::Point2d at;        // centre at frame index ref, canvas (world) coordinates
  int ref = 0;
  double heading = 0;    // direction of motion at ref, radians
  double speed = 0;      // canvas units per frame
  double turn = 0;       // radians per frame
  cv::Size2d size;       // canvas units
  cv::Point2d centre(int i) const {
    const double t = i - ref;
    if (std::abs(turn) < 1e-9) return at + speed * t * cv::Point2d(std::cos(heading), std::sin(heading));
    const double h = heading + turn * t, r = speed / turn;
    return at + r * cv::Point2d(std::sin(h) - std::sin(heading), std::cos(heading) - std::cos(h));
  }
};

// Object-local coordinates (offset from the object's centre, canvas units) -> frame.
// With a similarity camera the object is painted on the canvas and moves with it. With the
// forward camera it is an upright billboard standing on the plane: its centre follows the
// plane, its image is not foreshortened and scales with 1 / depth (the plane's x axis is
// parallel to the image rows, so the stretch of that axis is f s / depth).
Mat3 object_to_frame(const Mat3& G, const ObjectPlan& o, int i, bool billboard) {
  const cv::Point2d c = o.centre(i);
  if (!billboard) return G * translation(c.x, c.y);
  const cv::Point2d p = apply(G, c);
  const double w = G(2, 0) * c.x + G(2, 1) * c.y + G(2, 2);
  const double b = std::hypot((G(0, 0) - p.x * G(2, 0)) / w, (G(1, 0) - p.y * G(2, 0)) / w);
  return {b, 0, p.x, 0, b, p.y, 0, 0, 1};
}

// How many frame pixels one canvas unit of the object covers at canvas point c.
double object_scale(const Mat3& G, cv::Point2d c, bool billboard) {
  ObjectPlan at;
  at.at = c;
  return billboard ? object_to_frame(G, at, 0, true)(0, 0) : local_scale(G, c);
}

std::array<cv::Point2f, 4> object_quad(const Mat3& G, const ObjectPlan& o, int i, bool billboard) {
  const Mat3 M = object_to_frame(G, o, i, billboard);
  const double hw = o.size.width * 0.5, hh = o.size.height * 0.5;
  const std::array<cv::Point2d, 4> corners{cv::Point2d(-hw, -hh), cv::Point2d(hw, -hh), cv::Point2d(hw, hh),
                                           cv::Point2d(-hw, hh)};
  std::array<cv::Point2f, 4> q;
  for (int j = 0; j < 4; ++j) q[j] = apply(M, corners[j]);
  return q;
}

double visible_fraction(const std::array<cv::Point2f, 4>& quad, cv::Size frame) {
  const double area = std::abs(cv::contourArea(std::vector<cv::Point2f>(quad.begin(), quad.end())));
  if (area <= 1e-9) return 0.0;
  const std::vector<cv::Point2f> rect{{-0.5f, -0.5f}, {frame.width - 0.5f, -0.5f},
                                      {frame.width - 0.5f, frame.height - 0.5f}, {-0.5f, frame.height - 0.5f}};
  std::vector<cv::Point2f> inter;
  const float a = cv::intersectConvexConvex(std::vector<cv::Point2f>(quad.begin(), quad.end()), rect, inter);
  return std::max(0.0, static_cast<double>(a)) / area;
}

cv::Rect2d quad_box(const std::array<cv::Point2f, 4>& q) {
  float x0 = q[0].x, x1 = q[0].x, y0 = q[0].y, y1 = q[0].y;
  for (const auto& p : q) { x0 = std::min(x0, p.x); x1 = std::max(x1, p.x); y0 = std::min(y0, p.y); y1 = std::max(y1, p.y); }
  return {x0, y0, x1 - x0, y1 - y0};
}

// Plans object trajectories by rejection sampling: each object gets a role (the first leaves
// the view, the second enters after frame 1) that is checked on the actual camera path, and
// objects are kept apart so ground-truth boxes never need occlusion reasoning.
std::vector<ObjectPlan> plan_objects(const SynthConfig& cfg, const std::vector<Mat3>& G, bool billboard,
                                     cv::RNG& rng) {
  const int n = cfg.frames;
  const cv::Size fs = cfg.size;
  std::vector<ObjectPlan> plans;
  std::vector<std::vector<double>> fracs;  // per object, per frame
  std::vector<Mat3> Ginv(G.size());
  for (std::size_t i = 0; i < G.size(); ++i) Ginv[i] = G[i].inv();
  // Objects should be in view most of the time: enter early, leave late.
  const int min_visible = std::max(2, (2 * n) / 5);
  const double max_side = 1.3 * cfg.object_size_max * fs.width;

  for (int k = 0; k < cfg.objects; ++k) {
    Role role = Role::Stay;
    if (cfg.objects == 1) role = Role::Cross;
    else if (k == 0) role = Role::Leave;
    else if (k == 1) role = Role::Enter;
    else role = static_cast<Role>(rng.uniform(0, 4));

    ObjectPlan best;
    std::vector<double> best_frac;
    int best_score = -1;
    for (int attempt = 0; attempt < 300; ++attempt) {
      // Relax after many failures: first the spacing, then the role.
      const bool need_role = attempt < 200;
      const bool need_apart = attempt < 100;
      const double side = rng.uniform(cfg.object_size_min, cfg.object_size_max) * fs.width;
      const double aspect = rng.uniform(0.6, 1.6);
      cv::Size2d px_size(side, std::min(side * aspect, 0.5 * fs.height));
      const double speed = rng.uniform(cfg.object_speed_min, cfg.object_speed_max + 1e-9);
      int ref = 0;
      cv::Point2d centre_f, dir;
      auto border_point = [&](cv::Point2d& normal_in) {
        const int side_idx = rng.uniform(0, 4);
        const double t = rng.uniform(0.15, 0.85);
        switch (side_idx) {
          case 0: normal_in = {1, 0}; return cv::Point2d(-0.5, t * fs.height);
          case 1: normal_in = {-1, 0}; return cv::Point2d(fs.width - 0.5, t * fs.height);
          case 2: normal_in = {0, 1}; return cv::Point2d(t * fs.width, -0.5);
          default: normal_in = {0, -1}; return cv::Point2d(t * fs.width, fs.height - 0.5);
        }
      };
      auto rotate = [](cv::Point2d v, double a) {
        return cv::Point2d(v.x * std::cos(a) - v.y * std::sin(a), v.x * std::sin(a) + v.y * std::cos(a));
      };
      cv::Point2d nin;
      const cv::Point2d bp = border_point(nin);
      const double half_along = 0.5 * std::abs(nin.x * px_size.width + nin.y * px_size.height) + 2.0;
      switch (role) {
        case Role::Enter:
          ref = static_cast<int>(rng.uniform(0.08, 0.3) * (n - 1)) + 1;
          dir = rotate(nin, rng.uniform(-0.9, 0.9));
          centre_f = bp - nin * half_along;
          break;
        case Role::Cross:
          ref = static_cast<int>(rng.uniform(0.05, 0.25) * (n - 1)) + 1;
          dir = rotate(nin, rng.uniform(-1.2, 1.2));
          centre_f = bp - nin * half_along;
          break;
        case Role::Leave:
          ref = std::min(n - 1, static_cast<int>(rng.uniform(0.6, 0.9) * (n - 1)));
          dir = rotate(-nin, rng.uniform(-0.9, 0.9));
          centre_f = bp - nin * half_along;
          break;
        case Role::Stay:
          ref = n / 2;
          centre_f = {rng.uniform(0.2, 0.8) * fs.width, rng.uniform(0.2, 0.8) * fs.height};
          dir = rotate({1, 0}, rng.uniform(0.0, 2 * kPi));
          break;
      }
      const cv::Point2d centre_c = apply(Ginv[ref], centre_f);
      const double scale = object_scale(G[ref], centre_c, billboard);
      ObjectPlan plan;
      plan.size = px_size / scale;
      plan.at = centre_c;
      plan.ref = ref;
      plan.heading = std::atan2(dir.y, dir.x);
      plan.speed = speed / scale;
      plan.turn = rng.uniform(-cfg.object_turn_max, cfg.object_turn_max + 1e-12) * kDeg;

      std::vector<double> frac(n);
      int visible = 0;
      bool apart = true;
      double largest = 0;  // largest side of the object's image while in view
      for (int i = 0; i < n; ++i) {
        const auto q = object_quad(G[i], plan, i, billboard);
        frac[i] = visible_fraction(q, fs);
        if (frac[i] >= kMinVisible) ++visible;
        if (frac[i] > 0) largest = std::max({largest, quad_box(q).width, quad_box(q).height});
        if (need_apart && frac[i] > 0) {
          const cv::Rect2d b = quad_box(q);
          const cv::Rect2d grown(b.x - 3, b.y - 3, b.width + 6, b.height + 6);
          for (std::size_t j = 0; j < plans.size() && apart; ++j) {
            if (fracs[j][i] > 0 && (grown & quad_box(object_quad(G[i], plans[j], i, billboard))).area() > 0) apart = false;
          }
        }
      }
      const bool enters = frac[0] < kMinVisible && visible > 0;
      const bool leaves = frac[n - 1] < kMinVisible && visible > 0;
      // Zoom and the forward camera change an object's image size; keep it near the range.
      bool role_ok = visible >= min_visible && largest <= max_side;
      if (role == Role::Enter) role_ok = role_ok && enters;
      if (role == Role::Leave) role_ok = role_ok && leaves && frac[0] >= kMinVisible;
      if (role == Role::Cross) role_ok = visible >= std::max(2, n / 4) && largest <= max_side && enters && leaves;
      if (role == Role::Stay) role_ok = visible >= (3 * n) / 5 && largest <= max_side;
      const int score = (visible > 0 ? 1 : 0) + (role_ok ? 2 : 0) + (apart ? 4 : 0);
      if (score > best_score) {
        best_score = score;
        best = plan;
        best_frac = frac;
      }
      if ((role_ok || !need_role) && (apart || !need_apart) && visible > 0) break;
    }
    plans.push_back(best);
    fracs.push_back(std::move(best_frac));
  }
  return plans;
}

// Alpha-blends the warped object (colour + mask) into dst.
void blend(cv::Mat& dst, const cv::Mat& color, const cv::Mat& alpha) {
  for (int y = 0; y < dst.rows; ++y) {
    auto* d = dst.ptr<cv::Vec3b>(y);
    const auto* c = color.ptr<cv::Vec3b>(y);
    const auto* a = alpha.ptr<std::uint8_t>(y);
    for (int x = 0; x < dst.cols; ++x) {
      const int w = a[x];
      if (w == 0) continue;
      for (int ch = 0; ch < 3; ++ch) d[x][ch] = static_cast<std::uint8_t>((d[x][ch] * (255 - w) + c[x][ch] * w + 127) / 255);
    }
  }
}

// Sensor noise, measured faster than cv::RNG::fill(NORMAL) (about 11 ns per sample here, 60%
// of the whole generator): the output is 8-bit, so round(bg + n) = bg + round(n), and
// round(n) can be drawn from a table of 65536 rounded Gaussian samples indexed by 16-bit
// words of a xorshift64* stream (an exact draw from that empirical distribution).
class SensorNoise {
 public:
  SensorNoise(double sigma, cv::RNG& rng) : table_(65536), state_(rng.state | 1) {
    for (auto& v : table_) v = static_cast<std::int16_t>(std::lround(rng.gaussian(sigma)));
  }
  // dst = saturate(src + noise), element-wise over all channels.
  void add(const cv::Mat& src, cv::Mat& dst) {
    dst.create(src.size(), src.type());
    const int n = src.cols * src.channels();
    for (int y = 0; y < src.rows; ++y) {
      const auto* s = src.ptr<std::uint8_t>(y);
      auto* d = dst.ptr<std::uint8_t>(y);
      int x = 0;
      for (; x + 4 <= n; x += 4) {
        const std::uint64_t r = next();
        for (int k = 0; k < 4; ++k) d[x + k] = cv::saturate_cast<std::uint8_t>(s[x + k] + table_[(r >> (16 * k)) & 0xFFFF]);
      }
      const std::uint64_t r = next();
      for (int k = 0; x < n; ++x, ++k) d[x] = cv::saturate_cast<std::uint8_t>(s[x] + table_[(r >> (16 * k)) & 0xFFFF]);
    }
  }

 private:
  std::uint64_t next() {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1DULL;
  }
  std::vector<std::int16_t> table_;
  std::uint64_t state_;
};

Warp to_warp(const Mat3& H_in, bool perspective) {
  Mat3 H = H_in * (1.0 / H_in(2, 2));
  Warp w = Warp::identity(perspective ? WarpModelKind::Homography : WarpModelKind::Similarity);
  if (perspective) {
    for (int j = 0; j < 8; ++j) w.params[static_cast<std::size_t>(j)] = H(j / 3, j % 3);
    w.H_cur_prev = H;
  } else {
    // A product of similarities; average the two estimates of a and b against rounding.
    const double a = 0.5 * (H(0, 0) + H(1, 1)), b = 0.5 * (H(1, 0) - H(0, 1));
    w.params[0] = a;
    w.params[1] = b;
    w.params[2] = H(0, 2);
    w.params[3] = H(1, 2);
    w.H_cur_prev = Mat3(a, -b, H(0, 2), b, a, H(1, 2), 0, 0, 1);
  }
  return w;
}

}  // namespace

SynthSequence generate_synthetic(const SynthConfig& cfg) {
  validate(cfg);
  cv::RNG rng_camera = stream(cfg.seed, 1), rng_texture = stream(cfg.seed, 2);
  cv::RNG rng_objects = stream(cfg.seed, 3), rng_noise = stream(cfg.seed, 4);
  const int n = cfg.frames;
  const cv::Size fs = cfg.size;

  CameraPath path = cfg.camera == CameraMotion::Forward ? forward_path(cfg, rng_camera)
                    : cfg.camera == CameraMotion::Jump  ? jump_path(cfg, rng_camera)
                                                        : similarity_path(cfg, rng_camera);

  // Canvas: the union of what every frame sees (plus a margin), so it never has to be
  // extended and its size does not depend on the objects.
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  const std::array<cv::Point2d, 4> corners{cv::Point2d(-1, -1), cv::Point2d(fs.width, -1),
                                           cv::Point2d(fs.width, fs.height), cv::Point2d(-1, fs.height)};
  for (const auto& G : path.G) {
    const Mat3 Gi = G.inv();
    for (const auto& c : corners) {
      const cv::Vec3d q = Gi * cv::Vec3d(c.x, c.y, 1.0);
      if (q[2] <= 0) throw std::logic_error("synth: camera sees past the horizon of the plane");
      u0 = std::min(u0, q[0] / q[2]); u1 = std::max(u1, q[0] / q[2]);
      v0 = std::min(v0, q[1] / q[2]); v1 = std::max(v1, q[1] / q[2]);
    }
  }
  const double margin = 6.0;
  u0 = std::floor(u0 - margin); v0 = std::floor(v0 - margin);
  const cv::Size canvas_size(static_cast<int>(std::ceil(u1 + margin - u0)) + 1,
                             static_cast<int>(std::ceil(v1 + margin - v0)) + 1);
  if (static_cast<double>(canvas_size.width) * canvas_size.height > 64.0e6)
    throw ConfigError(fmt::format("synth.size ({}x{}) with synth.camera_speed ({}) needs a canvas "
                                  "of {}x{}, too large",
                                  fs.width, fs.height, cfg.camera_speed, canvas_size.width, canvas_size.height));
  // From here on G maps canvas pixels to frame pixels.
  const Mat3 offset = translation(u0, v0);
  for (auto& G : path.G) G = G * offset;

  // Perspective minifies the far part of the plane: blur a little more against aliasing.
  cv::Mat canvas = cfg.background.empty()
                       ? make_texture(canvas_size, rng_texture, path.perspective ? 1.2 : 0.6, path.perspective ? 2.0 : 1.0)
                       : photo_canvas(cfg.background, canvas_size);
  if (cfg.background_contrast < 1.0) {
    const double mean = cv::mean(canvas)[0];  // one grey for all channels keeps the hues
    canvas.convertTo(canvas, -1, cfg.background_contrast, (1.0 - cfg.background_contrast) * mean);
  }

  std::vector<ObjectPlan> plans = plan_objects(cfg, path.G, path.perspective, rng_objects);
  std::vector<ObjectLook> looks;
  looks.reserve(plans.size());
  for (const auto& p : plans) looks.push_back(make_object(p.size, cfg.object_contrast, rng_objects));

  SynthSequence seq;
  seq.config = cfg;
  seq.frames.resize(static_cast<std::size_t>(n));
  seq.ego_truth.reserve(static_cast<std::size_t>(n - 1));

  // Per-frame scratch, allocated once.
  cv::Mat bg(fs, CV_8UC3), obj_buf(fs, CV_8UC3), mask_buf(fs, CV_8UC1);
  SensorNoise noise(cfg.noise_sigma, rng_noise);

  for (int i = 0; i < n; ++i) {
    const Mat3& G = path.G[static_cast<std::size_t>(i)];
    if (path.perspective) {
      cv::warpPerspective(canvas, bg, cv::Mat(G), fs, cv::INTER_LINEAR, cv::BORDER_REFLECT);
    } else {
      cv::warpAffine(canvas, bg, cv::Mat(G).rowRange(0, 2), fs, cv::INTER_LINEAR, cv::BORDER_REFLECT);
    }
    for (std::size_t k = 0; k < plans.size(); ++k) {
      const ObjectPlan& o = plans[k];
      const ObjectLook& look = looks[k];
      const Mat3 obj_to_frame = object_to_frame(G, o, i, path.perspective);
      const auto quad = object_quad(G, o, i, path.perspective);
      const cv::Rect2d qb = quad_box(quad);
      const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(qb.x)) - 1, static_cast<int>(std::floor(qb.y)) - 1,
                                    static_cast<int>(std::ceil(qb.width)) + 3, static_cast<int>(std::ceil(qb.height)) + 3) &
                           cv::Rect(0, 0, fs.width, fs.height);
      if (roi.empty()) continue;
      // Patch pixel -> object-local: the patch's centre at the object's centre.
      const double sx = o.size.width / (look.patch.cols - 2), sy = o.size.height / (look.patch.rows - 2);
      const Mat3 patch_to_local(sx, 0, -sx * (look.patch.cols - 1) * 0.5, 0, sy, -sy * (look.patch.rows - 1) * 0.5,
                                0, 0, 1);
      // Affine in every mode (similarity canvas, or billboard under the forward camera).
      const Mat3 M = translation(-roi.x, -roi.y) * obj_to_frame * patch_to_local;
      cv::Mat ocol = obj_buf(cv::Rect(0, 0, roi.width, roi.height));
      cv::Mat omask = mask_buf(cv::Rect(0, 0, roi.width, roi.height));
      const cv::Mat M23 = cv::Mat(M).rowRange(0, 2);
      cv::warpAffine(look.patch, ocol, M23, roi.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      cv::warpAffine(look.mask, omask, M23, roi.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      // A magnified patch (forward camera, zoom-in) would get an edge ramp wider than one
      // pixel: steepen it back around the half-coverage level.
      const double gain = local_scale(M, cv::Point2d((look.patch.cols - 1) * 0.5, (look.patch.rows - 1) * 0.5));
      if (gain > 1.05) omask.convertTo(omask, CV_8U, gain, 127.5 * (1.0 - gain));
      cv::Mat dst = bg(roi);
      blend(dst, ocol, omask);

      // Ground truth: the box of the visible part (mask at least half covering a pixel);
      // an object less than kMinVisible in view gets an ignore row (conf 0), not no row, so
      // a correct detection of it entering or leaving is not counted as a false one.
      const double visible = cv::sum(omask)[0] / 255.0;
      const std::vector<cv::Point2f> qv(quad.begin(), quad.end());
      const double full = std::abs(cv::contourArea(qv)) * look.mask_area /
                          ((look.patch.cols - 2.0) * (look.patch.rows - 2.0));
      if (full <= 0) continue;
      const bool considered = visible / full >= kMinVisible;
      int x0 = roi.width, y0 = roi.height, x1 = -1, y1 = -1;
      for (int y = 0; y < omask.rows; ++y) {
        const auto* m = omask.ptr<std::uint8_t>(y);
        for (int x = 0; x < omask.cols; ++x) {
          if (m[x] >= 128) { x0 = std::min(x0, x); x1 = std::max(x1, x); y0 = std::min(y0, y); y1 = std::max(y1, y); }
        }
      }
      if (x1 < 0) continue;
      BoxRecord r;
      r.frame = i + 1;
      r.id = static_cast<int>(k) + 1;
      r.box = cv::Rect2d(roi.x + x0, roi.y + y0, x1 - x0 + 1, y1 - y0 + 1);
      r.confidence = considered ? 1.0 : 0.0;
      r.object_class = 1;
      seq.ground_truth.push_back(r);
    }
    Frame& f = seq.frames[static_cast<std::size_t>(i)];
    f.index = i + 1;
    f.timestamp = f.index / 30.0;
    f.source = fmt::format("synthetic:{}:seed{}", to_string(cfg.camera), cfg.seed);
    if (cfg.noise_sigma > 0) {
      noise.add(bg, f.color);
    } else {
      bg.copyTo(f.color);
    }
    cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
    if (i > 0) seq.ego_truth.push_back(to_warp(G * path.G[static_cast<std::size_t>(i - 1)].inv(), path.perspective));
  }
  return seq;
}

void write_synthetic(const SynthSequence& seq, const std::filesystem::path& outdir,
                     const SynthWriteOptions& options) {
  if (options.extension != "png" && options.extension != "jpg")
    throw ConfigError(fmt::format("synth write: extension '{}' must be png or jpg", options.extension));
  if (options.jpeg_quality < 1 || options.jpeg_quality > 100)
    throw ConfigError(fmt::format("synth write: jpeg quality ({}) must be in [1, 100]", options.jpeg_quality));
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create folder: {}", outdir.string(), ec.message()));
  // Frames of an earlier, longer run into the same folder would be read as part of this one:
  // remove files of our own naming pattern (frame_NNNNNN.png / .jpg), nothing else.
  for (const auto& entry : std::filesystem::directory_iterator(outdir, ec)) {
    const std::string name = entry.path().filename().string();
    const bool ours = name.size() == 16 && name.rfind("frame_", 0) == 0 &&
                      std::all_of(name.begin() + 6, name.begin() + 12, [](char ch) { return ch >= '0' && ch <= '9'; }) &&
                      (name.substr(12) == ".png" || name.substr(12) == ".jpg");
    std::error_code rm;
    if (ours && entry.is_regular_file(rm)) std::filesystem::remove(entry.path(), rm);
  }
  std::vector<int> params;
  if (options.extension == "jpg") params = {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality};
  for (const auto& f : seq.frames) {
    const auto file = outdir / fmt::format("frame_{:06d}.{}", f.index, options.extension);
    if (!cv::imwrite(file.string(), f.color, params)) throw InputError(fmt::format("{}: cannot write image", file.string()));
  }
  MotWriter gt(outdir / "gt.txt", MotWriter::Kind::GroundTruth);
  for (const auto& r : seq.ground_truth) gt.write(r);
  gt.close();
  EgoCsvWriter ego(outdir / "ego_gt.csv");
  for (std::size_t i = 0; i < seq.ego_truth.size(); ++i) {
    EgoMotion m;
    m.warp = seq.ego_truth[i];
    m.ok = true;
    m.estimator = "truth";
    ego.write(seq.frames[i + 1].index, m);
  }
  ego.close();
}

}  // namespace egotrack
