#include "egotrack/evaluation/particle_precision.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack {

ParticleWeightOnMask weight_on_mask(std::span<const Particle> particles, const cv::Mat& mask) {
  if (mask.type() != CV_8UC1) throw std::invalid_argument("weight_on_mask: the mask must be CV_8UC1");
  ParticleWeightOnMask w;
  for (const Particle& p : particles) {
    w.total += p.weight;
    const double xf = std::floor(p.x + 0.5), yf = std::floor(p.y + 0.5);
    if (!(xf >= 0 && yf >= 0 && xf < mask.cols && yf < mask.rows)) continue;  // also NaN
    if (mask.at<std::uint8_t>(static_cast<int>(yf), static_cast<int>(xf)) != 0) w.on_objects += p.weight;
  }
  return w;
}

ParticlePrecisionReport particle_precision(const ParticleLog& log, const std::vector<ObjectMaskFile>& masks) {
  ParticlePrecisionReport r;
  double total = 0.0, on = 0.0;
  std::size_t m = 0;
  auto mask_frame = [&](std::size_t i) { return masks[i].frame; };
  for (const ParticleFrame& f : log.frames) {
    while (m < masks.size() && mask_frame(m) < f.frame) r.without_particles.push_back(mask_frame(m++));
    if (m == masks.size() || mask_frame(m) != f.frame) {
      r.without_mask.push_back(f.frame);
      continue;
    }
    const cv::Mat mask = read_object_mask(masks[m++]);
    if (mask.size() != log.size) {
      throw InputError(fmt::format("{}: mask is {}x{}, the particles' frames are {}x{}", masks[m - 1].path.string(),
                                   mask.cols, mask.rows, log.size.width, log.size.height));
    }
    const ParticleWeightOnMask w = weight_on_mask(f.particles, mask);
    r.per_frame.push_back({f.frame, static_cast<int>(f.particles.size()), w.total, w.on_objects, w.precision()});
    total += w.total;
    on += w.on_objects;
  }
  while (m < masks.size()) r.without_particles.push_back(mask_frame(m++));
  r.precision = total > 0 ? on / total : 0.0;
  return r;
}

std::string particle_precision_json(const ParticlePrecisionReport& r, bool per_frame) {
  nlohmann::json j{{"precision", r.precision},
                   {"frames", r.per_frame.size()},
                   {"frames_without_mask", r.without_mask},
                   {"frames_without_particles", r.without_particles}};
  if (per_frame) {
    j["per_frame"] = nlohmann::json::array();
    for (const auto& f : r.per_frame) {
      j["per_frame"].push_back({{"frame", f.frame},
                                {"particles", f.particles},
                                {"weight", f.weight},
                                {"on_objects", f.on_objects},
                                {"precision", f.precision}});
    }
  }
  return j.dump();
}

std::string frame_ranges(const std::vector<int>& frames) {
  std::string out;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += j == i ? fmt::format("{}", frames[i]) : fmt::format("{}-{}", frames[i], frames[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace egotrack
