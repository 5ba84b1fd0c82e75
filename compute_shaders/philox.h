// Constants of Philox-4x32-10 (philox.glsl and reconstruction/philox.h).
#ifndef SB_PHILOX_H
#define SB_PHILOX_H
#include "interface.h"

SB_CONSTANT(PHILOX_ROUNDS, 10)
SB_CONSTANT(PHILOX_M0, 0xD2511F53u)
SB_CONSTANT(PHILOX_M1, 0xCD9E8D57u)
SB_CONSTANT(PHILOX_W0, 0x9E3779B9u)  // the key's bump per round: the golden ratio and sqrt(3) - 1
SB_CONSTANT(PHILOX_W1, 0xBB67AE85u)

#endif
