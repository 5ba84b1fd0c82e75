#include "reconstruction/icp.h"

namespace sb {

GpuIcp::GpuIcp(gpu::Context& context, IcpOptions options, std::uint32_t workgroup_size)
    : IcpStage(options), correspondence_(context, workgroup_size) {}

void GpuIcp::set_surface(const TriangleMesh& surface) { correspondence_.set_surface(surface); }

}  // namespace sb
