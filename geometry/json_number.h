// Whole numbers read from JSON files, checked: nlohmann's get<int>() truncates 1.9 to 1 and
// wraps 1e12 to a negative int, so a damaged file would be read as another plausible one.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace sb {

// `value` as a whole number in [min, max]; std::invalid_argument naming `what` where it is not
// a number, not whole (1.9; 2.0 is 2) or out of range.
inline std::int64_t whole_number(const nlohmann::json& value, std::int64_t min, std::int64_t max,
                                 const std::string& what) {
  const auto range = [&] { return " (" + std::to_string(min) + " to " + std::to_string(max) + ")"; };
  if (value.is_number_unsigned()) {
    const auto v = value.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(max) || (min > 0 && v < static_cast<std::uint64_t>(min)))
      throw std::invalid_argument(what + " is " + std::to_string(v) + ", out of range" + range());
    return static_cast<std::int64_t>(v);
  }
  if (value.is_number_integer()) {
    const auto v = value.get<std::int64_t>();
    if (v < min || v > max) throw std::invalid_argument(what + " is " + std::to_string(v) + ", out of range" + range());
    return v;
  }
  if (value.is_number_float()) {
    const double v = value.get<double>();
    if (!std::isfinite(v) || v != std::floor(v))
      throw std::invalid_argument(what + " is " + value.dump() + ", not a whole number");
    if (v < static_cast<double>(min) || v > static_cast<double>(max))
      throw std::invalid_argument(what + " is " + value.dump() + ", out of range" + range());
    return static_cast<std::int64_t>(v);
  }
  throw std::invalid_argument(what + " must be a whole number, not " + value.dump());
}

}  // namespace sb
