#pragma once
// Counter-based Gaussian noise: every sample is a pure function of (key, rollout, step), so the
// CPU threads and the GPU draw the same numbers for a seed without sharing generator state, and
// nothing has to be stored or copied. The bit source is SplitMix64 evaluated at a counter (its
// output function passes BigCrush); Box-Muller turns pairs of uniforms into normals.
#include <cstdint>

#include "state.hpp"

namespace mppi::core {

MPPI_HD std::uint64_t splitMix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ULL;

/// The key of one MPPI iteration: a different stream for every (seed, iteration).
MPPI_HD std::uint64_t noiseKey(std::uint64_t seed, std::uint64_t iteration) {
  return splitMix64(splitMix64(seed + kGoldenGamma) ^ (iteration * kGoldenGamma + 0x632BE59BD9B4E019ULL));
}

/// Uniform in the open interval (0, 1) from the top 24 bits.
MPPI_HD float unitUniform(std::uint32_t bits) {
  return (static_cast<float>(bits >> 8) + 0.5f) * (1.0f / 16777216.0f);
}

MPPI_HD void boxMuller(std::uint64_t bits, float& a, float& b) {
  const float u1 = unitUniform(static_cast<std::uint32_t>(bits));
  const float u2 = unitUniform(static_cast<std::uint32_t>(bits >> 32));
  const float r = sqrtf(-2.0f * logf(u1));
  // The angle as 2 pi u2 - pi in [-pi, pi), with cos/sin(t + pi) = -cos/sin(t): the GPU's fast
  // sin/cos (two MUFU ops, no branches in the rollout loop) are accurate to ~4e-7 only on
  // [-pi, pi], and fmaf makes the angle bitwise the same on CPU and GPU.
  const float theta = fmaf(6.2831853071795865f, u2, -3.14159265358979323f);
  float s, c;
#if defined(__CUDA_ARCH__) && defined(MPPI_CUDA_FAST_MATH)
  __sincosf(theta, &s, &c);  // CMake defines MPPI_CUDA_FAST_MATH for the --use_fast_math build
#else
  s = sinf(theta);
  c = cosf(theta);
#endif
  a = -r * c;
  b = -r * s;
}

/// Zero-mean noise for one control of rollout k at step j, scaled per channel by std_dev
/// (the square root of the diagonal of Sigma, Eq. 2.5).
MPPI_HD Control sampleControlNoise(std::uint64_t key, std::uint32_t k, std::uint32_t j,
                                   const Control& std_dev) {
  const std::uint64_t counter = ((static_cast<std::uint64_t>(k) << 32) | j) << 1;
  float n0, n1, n2, n3;
  boxMuller(splitMix64(key + counter * kGoldenGamma), n0, n1);
  boxMuller(splitMix64(key + (counter | 1u) * kGoldenGamma), n2, n3);
  return {std_dev.thrust * n0,
          {std_dev.body_rate.x * n1, std_dev.body_rate.y * n2, std_dev.body_rate.z * n3}};
}

}  // namespace mppi::core
