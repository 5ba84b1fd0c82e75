// A frame's cloud on the device, as the GPU point stages read it (camera frame, a dvec4 a
// point): uploaded once, with the first batch that reads it, or written there by the GPU
// stereo. ICP and both second prunings then bind this one buffer instead of each uploading the
// same points. The host keeps its own copy for the stages that run there.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "geometry/types.h"
#include "runtime/buffer.h"

namespace sb {

namespace gpu {
class Batch;
class Context;
}  // namespace gpu

class DeviceCloud {
 public:
  explicit DeviceCloud(gpu::Context& context) : context_(context) {}
  // These points, every one (non-finite ones too, so that index i is point i), uploaded by the
  // next upload().
  void set(const std::vector<Vec3>& points);
  // A buffer for up to `capacity` points that a GPU stage fills; written() then gives the count.
  gpu::Buffer& reserve(std::size_t capacity);
  void written(std::size_t count);
  // Adds the points of the last set() to `batch`, once.
  void upload(gpu::Batch& batch);
  std::size_t size() const { return size_; }
  gpu::Buffer& buffer() { return *buffer_; }

 private:
  gpu::Context& context_;
  std::optional<gpu::Buffer> buffer_;
  std::vector<double> pending_;  // dvec4s not uploaded yet
  std::size_t size_ = 0;
};

}  // namespace sb
