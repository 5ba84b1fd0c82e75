#include "reconstruction/fixed_order_sum.h"

#include <bit>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb {

std::uint32_t checked_workgroup_size(const FixedOrderSumOptions& options) {
  if (!std::has_single_bit(options.workgroup_size)) {
    throw std::invalid_argument("fixed-order sum: workgroup size " + std::to_string(options.workgroup_size) +
                                " is not a power of two");
  }
  return options.workgroup_size;
}

CpuFixedOrderSum::CpuFixedOrderSum(FixedOrderSumOptions options) : options_(options) {
  checked_workgroup_size(options_);
}

FixedOrderSumResult CpuFixedOrderSum::run(std::span<const float> values) {
  const auto start = std::chrono::steady_clock::now();
  FixedOrderSumResult result;
  const std::size_t wg = options_.workgroup_size;
  std::vector<float> current(values.begin(), values.end());
  std::vector<float> block(wg);
  while (!current.empty() && (result.passes == 0 || current.size() > 1)) {
    std::vector<float> next((current.size() + wg - 1) / wg);
    for (std::size_t b = 0; b < next.size(); ++b) {
      for (std::size_t i = 0; i < wg; ++i) block[i] = b * wg + i < current.size() ? current[b * wg + i] : 0.0f;
      for (std::size_t stride = wg / 2; stride > 0; stride /= 2) {
        for (std::size_t i = 0; i < stride; ++i) block[i] += block[i + stride];
      }
      next[b] = block[0];
    }
    current = std::move(next);
    ++result.passes;
  }
  result.sum = current.empty() ? 0.0f : current[0];
  result.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace sb
