// Shared by GLSL and C++: the convention every shader interface header in this folder uses,
// so that bindings and push-constant blocks are declared once for both sides.
//
//   SB_CONSTANT(NAME, value)        a uint constant (binding numbers, limits)
//   SB_CONSTANT_FLOAT(NAME, value)  a float constant
//   SB_PUSH_CONSTANTS_BEGIN(Type)   push-constant block; fields use uint, int, float only
//   SB_PUSH_CONSTANTS_END(Type)     (scalars only, so std430 and C++ layouts agree)
//   SB_INT_FUNCTION name(int ...)   an int function of ints, the same code in both languages
#ifndef SB_SHADER_INTERFACE_H
#define SB_SHADER_INTERFACE_H

#ifdef __cplusplus
#include <cstdint>
namespace sb::shader_types {
using uint = std::uint32_t;
}
#define SB_CONSTANT(NAME, VALUE) inline constexpr std::uint32_t NAME = VALUE;
#define SB_CONSTANT_FLOAT(NAME, VALUE) inline constexpr float NAME = VALUE;
#define SB_INT_FUNCTION inline constexpr int
#define SB_PUSH_CONSTANTS_BEGIN(TYPE) \
  struct TYPE {                       \
    using uint = ::sb::shader_types::uint;
#define SB_PUSH_CONSTANTS_END(TYPE) \
  }                                 \
  ;                                 \
  static_assert(sizeof(TYPE) % 4 == 0 && sizeof(TYPE) <= 128, "push constants: scalars, <= 128 B");
#else
#define SB_CONSTANT(NAME, VALUE) const uint NAME = VALUE;
#define SB_CONSTANT_FLOAT(NAME, VALUE) const float NAME = VALUE;
#define SB_INT_FUNCTION int
#define SB_PUSH_CONSTANTS_BEGIN(TYPE) layout(push_constant) uniform TYPE {
#define SB_PUSH_CONSTANTS_END(TYPE) \
  }                                 \
  pc;
#endif

#endif
