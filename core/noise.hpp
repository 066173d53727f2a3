#pragma once
// Counter-based Gaussian noise: every sample is a pure function of (key, rollout, step), so the
// CPU threads and the GPU draw the same numbers for a seed without sharing generator state, and
// nothing has to be stored or copied. The bit source is SplitMix64 evaluated at a counter (its
// output function passes BigCrush); Box-Muller turns pairs of uniforms into normals. Not cuRAND:
// its device generators have no host function per (key, rollout, step), so the CPU backend could
// not draw the same numbers, and parity could only be tested with stored noise.
#include <cstdint>

#include "core/state.hpp"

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

/// sin and cos of 2 pi u for u in [0, 1), as the same float operations on CPU and GPU (explicit
/// fmaf, so no compiler contracts them differently): the noise is then bitwise the same on both
/// wherever log and sqrt agree. Quadrant from rint(4u), exact; the rest, |x| <= pi/4, by the
/// Cephes minimax polynomials (about 1 ulp). It costs no branch and no range reduction: CUDA's
/// __sincosf was faster but its 4e-7 absolute error moved rollout costs by up to 4e-4 against
/// the CPU, over the parity test's 1e-4, and sincospif branches inside the rollout loop.
MPPI_HD void sinCosTwoPi(float u, float& s, float& c) {
  const float q = rintf(4.0f * u);
  const float x = (4.0f * u - q) * 1.57079632679489662f;
  const float x2 = x * x;
  const float sp = fmaf(fmaf(-1.9515295891e-4f, x2, 8.3321608736e-3f), x2, -1.6666654611e-1f) * x2;
  const float sin_x = fmaf(sp, x, x);
  const float cos_x =
      fmaf(fmaf(fmaf(fmaf(2.443315711809948e-5f, x2, -1.388731625493765e-3f), x2, 4.166664568298827e-2f), x2, -0.5f),
           x2, 1.0f);
  const int quadrant = static_cast<int>(q) & 3;  // sin/cos(x + quadrant pi/2)
  const float s0 = (quadrant & 1) ? cos_x : sin_x;
  const float c0 = (quadrant & 1) ? sin_x : cos_x;
  s = (quadrant & 2) ? -s0 : s0;
  c = (quadrant == 1 || quadrant == 2) ? -c0 : c0;
}

MPPI_HD void boxMuller(std::uint64_t bits, float& a, float& b) {
  const float u1 = unitUniform(static_cast<std::uint32_t>(bits));
  const float u2 = unitUniform(static_cast<std::uint32_t>(bits >> 32));
  const float r = sqrtf(-2.0f * logf(u1));
  float s, c;
  sinCosTwoPi(u2, s, c);
  a = r * c;
  b = r * s;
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
