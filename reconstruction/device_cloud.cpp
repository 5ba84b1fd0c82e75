#include "reconstruction/device_cloud.h"

#include <algorithm>
#include <stdexcept>

#include "reconstruction/internal.h"
#include "runtime/batch.h"

namespace sb {

void DeviceCloud::set(const std::vector<Vec3>& points) {
  pending_ = detail::to_dvec4s(points);
  size_ = points.size();
  // A buffer of at least one point: a stage may bind it before it holds any.
  gpu::ensure_capacity(context_, buffer_, std::max<std::size_t>(1, pending_.size()) * sizeof(double));
}

gpu::Buffer& DeviceCloud::reserve(std::size_t capacity) {
  pending_.clear();
  size_ = 0;
  return gpu::ensure_capacity(context_, buffer_, std::max<std::size_t>(1, capacity) * 4 * sizeof(double));
}

void DeviceCloud::written(std::size_t count) {
  if (!buffer_ || count * 4 * sizeof(double) > buffer_->size_bytes())
    throw std::logic_error("DeviceCloud: more points written than reserved");
  size_ = count;
}

void DeviceCloud::upload(gpu::Batch& batch) {
  if (!buffer_) throw std::logic_error("DeviceCloud: set or reserve it first");
  if (pending_.empty()) return;
  batch.upload<double>(*buffer_, pending_);
  pending_.clear();
}

}  // namespace sb
