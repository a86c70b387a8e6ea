#pragma once
// Test-only helper: a plausible, hand-made scene for the renderer (a textured frame with two
// moving boxes, their difference images, particles gathered on them, clusters and tracks),
// so render tests and docs/render_example.png need no pipeline. Deterministic for a seed.

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/video/render.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack::test {

struct RenderScene {
  Frame frame;
  MotionEvidence evidence;
  EgoMotion ego;
  std::vector<Particle> particles;
  std::vector<Cluster> clusters;
  std::vector<Track> tracks;
  double fps = 14.2;

  /// A view of the scene; `with_evidence = false` gives the first-frame input.
  [[nodiscard]] RenderInput input(bool with_evidence = true) const {
    return RenderInput{frame, with_evidence ? &evidence : nullptr, particles, clusters, tracks, fps, &ego};
  }
};

/// Builds the scene at `size` (the object layout scales with it).
inline RenderScene make_render_scene(cv::Size size = {320, 240}, int frame_index = 17, unsigned seed = 7) {
  RenderScene s;
  cv::RNG rng(seed);
  const double W = size.width, H = size.height;
  // Background: smooth colour gradient plus texture, like a street scene seen from afar.
  cv::Mat color(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    auto* row = color.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size.width; ++x) {
      const double t = std::sin(x * 0.11) * std::cos(y * 0.07) * 30;
      row[x] = cv::Vec3b(cv::saturate_cast<uchar>(90 + 60 * y / H + t), cv::saturate_cast<uchar>(110 + t),
                         cv::saturate_cast<uchar>(70 + 80 * x / W - t));
    }
  }
  cv::Mat noise(size, CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(12));
  color += noise;
  const cv::Rect2d obj_a(0.18 * W, 0.35 * H, 0.14 * W, 0.30 * H);  // a pedestrian-like box
  const cv::Rect2d obj_b(0.60 * W, 0.55 * H, 0.22 * W, 0.16 * H);  // a car-like box
  cv::rectangle(color, cv::Rect(obj_a), cv::Scalar(40, 40, 200), cv::FILLED);
  cv::rectangle(color, cv::Rect(obj_b), cv::Scalar(200, 160, 40), cv::FILLED);
  s.frame.index = frame_index;
  s.frame.timestamp = frame_index / 25.0;
  s.frame.color = color;
  cv::cvtColor(color, s.frame.gray, cv::COLOR_BGR2GRAY);
  s.frame.source = "synthetic";

  // Evidence: blobs on the objects (the compensated difference), texture everywhere in the raw one.
  auto& ev = s.evidence;
  ev.frame = frame_index;
  ev.trusted = true;
  ev.diff = cv::Mat::zeros(size, CV_32F);
  ev.raw_diff = cv::Mat::zeros(size, CV_32F);
  ev.valid = cv::Mat(size, CV_8U, cv::Scalar(255));
  const int margin = std::max(4, size.width / 40);
  ev.valid.colRange(size.width - margin, size.width).setTo(0);
  ev.valid.rowRange(0, margin / 2).setTo(0);
  for (const auto& r : {obj_a, obj_b}) {
    cv::rectangle(ev.diff, cv::Rect(r), cv::Scalar(0.35), 2);
    cv::rectangle(ev.diff, cv::Rect(r + cv::Point2d(r.width * 0.3, r.height * 0.3)) & cv::Rect(r), cv::Scalar(0.2), cv::FILLED);
  }
  cv::Mat n(size, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, 0.02);
  ev.diff = cv::max(ev.diff + n, 0.0);
  ev.diff.setTo(0, ev.valid == 0);
  cv::Mat grad;
  cv::Sobel(s.frame.gray, grad, CV_32F, 1, 0);
  ev.raw_diff = cv::min(cv::abs(grad) / 400.0, 1.0);
  ev.raw_diff = cv::max(ev.raw_diff, ev.diff);
  cv::integral(ev.diff, ev.integral, CV_64F);

  s.ego.ok = true;
  s.ego.estimator = "two-pass";
  s.ego.matches = 212;
  s.ego.inliers = 187;
  s.ego.rms = 0.31;

  // Particles: most on the objects with high weight, the rest scattered with low weight.
  const int n_on = 1200, n_off = 800;
  for (int i = 0; i < n_on + n_off; ++i) {
    Particle p;
    if (i < n_on) {
      const auto& r = (i % 3 == 0) ? obj_b : obj_a;
      p.x = static_cast<float>(r.x + r.width * (0.5 + rng.gaussian(0.22)));
      p.y = static_cast<float>(r.y + r.height * (0.5 + rng.gaussian(0.22)));
      p.weight = static_cast<float>(std::exp(rng.uniform(-1.0, 0.0)));
    } else {
      p.x = static_cast<float>(rng.uniform(0.0, W));
      p.y = static_cast<float>(rng.uniform(0.0, H));
      p.weight = static_cast<float>(std::exp(rng.uniform(-6.0, -3.0)));
    }
    p.vx = 1.5f;
    s.particles.push_back(p);
  }
  double sum = 0;
  for (const auto& p : s.particles) sum += p.weight;
  for (auto& p : s.particles) p.weight = static_cast<float>(p.weight / sum);

  int id = 3;
  for (const auto& r : {obj_a, obj_b}) {
    Cluster c;
    c.num_particles = 400;
    c.mass = 0.3;
    c.mean = (r.tl() + r.br()) * 0.5;
    const double sx = r.width * 0.22, sy = r.height * 0.22;
    c.covariance = cv::Matx22d(sx * sx, 0.3 * sx * sy, 0.3 * sx * sy, sy * sy);
    c.box = r;
    c.evidence = 0.2;
    s.clusters.push_back(c);

    Track t;
    t.id = id;
    id += 9;
    t.state = TrackState::Confirmed;
    t.box = r;
    t.centre = c.mean;
    t.velocity = {1.5, -0.5};
    t.age = 12;
    t.hits = 11;
    t.confidence = 0.8;
    for (int k = 15; k >= 0; --k) t.trail.push_back(t.centre - cv::Point2d(k * 0.012 * W, -k * 0.004 * H + std::sin(k * 0.5) * 0.01 * H));
    s.tracks.push_back(t);
  }
  Track tentative;
  tentative.id = 40;
  tentative.state = TrackState::Tentative;
  tentative.box = cv::Rect2d(0.45 * W, 0.12 * H, 0.10 * W, 0.12 * H);
  tentative.centre = (tentative.box.tl() + tentative.box.br()) * 0.5;
  s.tracks.push_back(tentative);
  return s;
}

}  // namespace egotrack::test
