#include "egotrack/tracking/particle_model.hpp"

#include <algorithm>

namespace egotrack {

template class AdaptiveParticleFilter<PositionVelocityModel>;

PositionVelocityModel::PositionVelocityModel(const ParticleFilterConfig& c)
    : position_noise_(static_cast<float>(c.position_noise)),
      velocity_noise_(static_cast<float>(c.velocity_noise)),
      damping_(static_cast<float>(c.velocity_damping)),
      window_(std::max(1, c.window)),
      half_(std::max(1, c.window) / 2),
      full_area_(static_cast<long long>(window_) * window_),
      floor_(c.likelihood_floor),
      power_(c.likelihood_power),
      inv_area_(1.0 / (static_cast<double>(std::max(1, c.window)) * std::max(1, c.window))),
      inv_bin_(static_cast<float>(1.0 / c.bin_size)),
      inv_bin_v_(static_cast<float>(1.0 / c.bin_velocity)) {
  // A spawned particle knows nothing of its object's motion: give it the spread the velocity
  // random walk settles to, so it is as likely to match a mover as resampled ones are.
  const double d2 = c.velocity_damping * c.velocity_damping;
  const double stationary = d2 < 1.0 ? c.velocity_noise / std::sqrt(1.0 - d2) : 4.0 * c.velocity_noise;
  spawn_velocity_ = static_cast<float>(std::min(stationary, 4.0 * c.velocity_noise));
}

DefaultParticleFilter make_default_filter(const ParticleFilterConfig& config) {
  validate(config);
  return DefaultParticleFilter(PositionVelocityModel(config), config);
}

void to_particles(const DefaultParticleFilter& filter, std::vector<Particle>& out) {
  const auto states = filter.states();
  const auto weights = filter.weights();
  out.resize(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    const auto& s = states[i];
    out[i] = Particle{s.x, s.y, s.vx, s.vy, weights[i]};
  }
}

std::vector<Particle> to_particles(const DefaultParticleFilter& filter) {
  std::vector<Particle> out;
  to_particles(filter, out);
  return out;
}

}  // namespace egotrack
