// Philox-4x32-10 on the host: the same function as compute_shaders/philox.glsl, so a CPU
// reference draws exactly the numbers its GPU twin draws.
#pragma once

#include <array>
#include <cstdint>

#include "compute_shaders/philox.h"

namespace sb {

inline std::array<std::uint32_t, 4> philox4x32(std::array<std::uint32_t, 4> counter, std::array<std::uint32_t, 2> key) {
  for (std::uint32_t round = 0; round < PHILOX_ROUNDS; ++round) {
    if (round > 0) {
      key[0] += PHILOX_W0;
      key[1] += PHILOX_W1;
    }
    const std::uint64_t p0 = std::uint64_t{PHILOX_M0} * counter[0];
    const std::uint64_t p1 = std::uint64_t{PHILOX_M1} * counter[2];
    const auto hi0 = static_cast<std::uint32_t>(p0 >> 32), lo0 = static_cast<std::uint32_t>(p0);
    const auto hi1 = static_cast<std::uint32_t>(p1 >> 32), lo1 = static_cast<std::uint32_t>(p1);
    counter = {hi1 ^ counter[1] ^ key[0], lo1, hi0 ^ counter[3] ^ key[1], lo0};
  }
  return counter;
}

// A uniform index below n from a random word (philox_below in philox.glsl).
inline std::uint32_t philox_below(std::uint32_t word, std::uint32_t n) {
  return static_cast<std::uint32_t>((std::uint64_t{word} * n) >> 32);
}

}  // namespace sb
