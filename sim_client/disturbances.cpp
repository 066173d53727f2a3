#include "sim_client/disturbances.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mppi::sim {

WindField::WindField(core::Vec3 mean_m_s, float gust_std_m_s, float gust_time_s, std::uint64_t seed)
    : mean_(mean_m_s), std_(gust_std_m_s), tau_(std::max(gust_time_s, 1e-3f)), rng_(seed ^ 0x57494e44ull) {
  if (std_ > 0.0f) gust_ = {std_ * normal_(rng_), std_ * normal_(rng_), std_ * normal_(rng_)};  // stationary start
}

core::Vec3 WindField::at(double t) {
  const double h = t - t_;
  if (std_ > 0.0f && h > 0.0) {
    // Exact discretisation of dg = -g / tau dt + std sqrt(2 / tau) dW over h.
    const auto keep = static_cast<float>(std::exp(-h / tau_));
    const float spread = std_ * std::sqrt(1.0f - keep * keep);
    gust_ = {keep * gust_.x + spread * normal_(rng_), keep * gust_.y + spread * normal_(rng_),
             keep * gust_.z + spread * normal_(rng_)};
  }
  t_ = std::max(t_, t);
  return mean_ + gust_;
}

EstimationNoise::EstimationNoise(float scale, std::uint64_t seed, EstimationNoiseStd std)
    : scale_(scale), std_(std), rng_(seed ^ 0x4e4f495345ull) {}

core::Vec3 EstimationNoise::draw(float sigma) {
  const float s = scale_ * sigma;
  return {s * normal_(rng_), s * normal_(rng_), s * normal_(rng_)};
}

core::State EstimationNoise::apply(const core::State& truth) {
  if (scale_ <= 0.0f) return truth;
  core::State seen = truth;
  seen.position = truth.position + draw(std_.position_m);
  seen.velocity = truth.velocity + draw(std_.velocity_m_s);
  seen.body_rate = truth.body_rate + draw(std_.body_rate_rad_s);
  const core::Vec3 tilt = draw(std_.attitude_rad);  // a small rotation in the body frame
  seen.orientation = core::normalized(
      core::multiply(truth.orientation, core::Quat{1.0f, 0.5f * tilt.x, 0.5f * tilt.y, 0.5f * tilt.z}));
  return seen;
}

CommandDelay::CommandDelay(float latency_s, float jitter_s, std::uint64_t seed)
    : latency_(latency_s), jitter_(jitter_s), rng_(seed ^ 0x44454c4159ull) {}

void CommandDelay::send(double sent_s, const core::Control& command, bool immediate) {
  double arrival = sent_s;
  if (!immediate) {
    arrival += latency_;
    if (jitter_ > 0.0f) arrival += std::uniform_real_distribution<double>(0.0, jitter_)(rng_);
  }
  in_flight_.push_back({arrival, sent_s, !immediate, ++sent_, command});
}

double CommandDelay::nextChange(double t) const {
  double next = std::numeric_limits<double>::infinity();
  for (const InFlight& c : in_flight_)
    if (c.arrival_s > t && c.order > current_order_) next = std::min(next, c.arrival_s);
  return next;
}

const core::Control& CommandDelay::flownAt(double t) {
  for (auto it = in_flight_.begin(); it != in_flight_.end();) {
    if (it->arrival_s <= t) {
      if (it->order > current_order_) {
        current_order_ = it->order;
        current_ = it->command;
        arrived_ = true;
        if (it->over_link) last_link_latency_ = it->arrival_s - it->sent_s;
      }
      it = in_flight_.erase(it);
    } else {
      ++it;
    }
  }
  return current_;
}

}  // namespace mppi::sim
