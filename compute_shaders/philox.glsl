// Philox-4x32-10 (Salmon, Moraes, Dror and Shaw, "Parallel random numbers: as easy as 1, 2, 3",
// SC 2011): four random words as a pure function of a 128-bit counter and a 64-bit key, so any
// invocation draws its own numbers in any order. sb::philox4x32 (reconstruction/philox.h) is
// the same function on the host.
#ifndef SB_PHILOX_GLSL
#define SB_PHILOX_GLSL
#include "philox.h"

uvec4 philox4x32(uvec4 counter, uvec2 key) {
  for (uint round = 0u; round < PHILOX_ROUNDS; ++round) {
    if (round > 0u) key += uvec2(PHILOX_W0, PHILOX_W1);
    uint hi0, lo0, hi1, lo1;
    umulExtended(PHILOX_M0, counter.x, hi0, lo0);
    umulExtended(PHILOX_M1, counter.z, hi1, lo1);
    counter = uvec4(hi1 ^ counter.y ^ key.x, lo1, hi0 ^ counter.w ^ key.y, lo0);
  }
  return counter;
}

// A uniform index below n from a random word (the high word of word * n).
uint philox_below(uint word, uint n) {
  uint hi, lo;
  umulExtended(word, n, hi, lo);
  return hi;
}

#endif
