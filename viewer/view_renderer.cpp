#include "viewer/view_renderer.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <ostream>
#include <stdexcept>

#include "geometry/files.h"

namespace sb::viewer {
namespace {

void image_barrier(const vk::raii::CommandBuffer& cmd, vk::Image image, vk::ImageLayout from, vk::ImageLayout to,
                   vk::AccessFlags src_access, vk::AccessFlags dst_access, vk::PipelineStageFlags src_stage,
                   vk::PipelineStageFlags dst_stage) {
  const vk::ImageMemoryBarrier barrier(src_access, dst_access, from, to, VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED,
                                       image, {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1});
  cmd.pipelineBarrier(src_stage, dst_stage, {}, {}, {}, barrier);
}

}  // namespace

ViewRenderer::ViewRenderer(const GraphicsDevice& gpu, vk::Format colour_format, vk::Format depth_format)
    : gpu_(&gpu),
      render_pass_(make_render_pass(gpu, colour_format, depth_format, vk::ImageLayout::ePresentSrcKHR)),
      drawers_(gpu, render_pass_) {}

void ViewRenderer::upload(const DrawScene& scene) { drawers_.upload(scene); }

// Fills a camera texture's staging buffer with a BGRA copy of `image` (mono8 or BGR).
void ViewRenderer::fill_camera(const cv::Mat& image, CameraTexture& tex) {
  cv::Mat bgra;
  cv::cvtColor(image, bgra, image.channels() == 1 ? cv::COLOR_GRAY2BGRA : cv::COLOR_BGR2BGRA);
  const vk::Extent2D extent(static_cast<std::uint32_t>(bgra.cols), static_cast<std::uint32_t>(bgra.rows));
  if (extent != tex.extent) {
    tex.image = Image(*gpu_, extent, vk::Format::eB8G8R8A8Unorm,
                      vk::ImageUsageFlagBits::eTransferDst | vk::ImageUsageFlagBits::eTransferSrc,
                      vk::ImageAspectFlagBits::eColor);
    tex.staging = HostBuffer(*gpu_, vk::DeviceSize{extent.width} * extent.height * 4, vk::BufferUsageFlagBits::eTransferSrc);
    tex.extent = extent;
  }
  std::memcpy(tex.staging.mapped, bgra.data, bgra.total() * 4);
  tex.valid = true;
}

void ViewRenderer::set_camera_images(const cv::Mat& left, const cv::Mat& right) {
  fill_camera(left, cameras_[0]);
  fill_camera(right, cameras_[1]);
}

void ViewRenderer::clear_camera_images() { cameras_[0].valid = cameras_[1].valid = false; }

std::array<PixelSize, 2> ViewRenderer::camera_image_sizes() const {
  return {PixelSize{cameras_[0].extent.width, cameras_[0].extent.height},
          PixelSize{cameras_[1].extent.width, cameras_[1].extent.height}};
}

void ViewRenderer::record(const vk::raii::CommandBuffer& cmd, const FrameTarget& target, const FrameView& view,
                          const std::function<void(const vk::raii::CommandBuffer&)>& overlay) {
  if (view.screenshot) {
    screenshot_ = HostBuffer(*gpu_, vk::DeviceSize{target.extent.width} * target.extent.height * 4,
                             vk::BufferUsageFlagBits::eTransferDst);
  }
  cmd.reset();
  cmd.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  const auto clear = scene_clear_values();
  const vk::Rect2D area({0, 0}, target.extent);
  cmd.beginRenderPass(vk::RenderPassBeginInfo(*render_pass_, target.framebuffer, area, clear),
                      vk::SubpassContents::eInline);
  const vk::Rect2D scene({view.scene.x, view.scene.y}, {view.scene.size.width, view.scene.size.height});
  drawers_.draw(cmd, view.camera, scene);
  overlay(cmd);
  cmd.endRenderPass();

  using S = vk::PipelineStageFlagBits;
  using A = vk::AccessFlagBits;
  const vk::Image target_image = target.image;
  const bool blit_cameras = view.show_cameras && target.can_copy && cameras_[0].valid && cameras_[1].valid;
  if (blit_cameras || view.screenshot) {
    image_barrier(cmd, target_image, vk::ImageLayout::ePresentSrcKHR, vk::ImageLayout::eTransferDstOptimal,
                  A::eColorAttachmentWrite, A::eTransferWrite | A::eTransferRead, S::eColorAttachmentOutput, S::eTransfer);
  }
  if (blit_cameras) {
    const auto width = static_cast<std::int32_t>(target.extent.width);
    const auto height = static_cast<std::int32_t>(target.extent.height);
    for (int c = 0; c < 2; ++c) {
      CameraTexture& tex = cameras_[c];
      image_barrier(cmd, *tex.image.image, vk::ImageLayout::eUndefined, vk::ImageLayout::eTransferDstOptimal, {},
                    A::eTransferWrite, S::eTopOfPipe, S::eTransfer);
      const vk::BufferImageCopy region(0, 0, 0, {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {0, 0, 0},
                                       vk::Extent3D(tex.extent, 1));
      cmd.copyBufferToImage(*tex.staging.buffer, *tex.image.image, vk::ImageLayout::eTransferDstOptimal, region);
      image_barrier(cmd, *tex.image.image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferSrcOptimal,
                    A::eTransferWrite, A::eTransferRead, S::eTransfer, S::eTransfer);
      // Clip the destination to the swapchain image.
      const PixelRect r = view.camera_rects[c];
      const std::int32_t x0 = std::clamp(r.x, 0, width);
      const std::int32_t y0 = std::clamp(r.y, 0, height);
      const std::int32_t x1 = std::clamp(r.x + static_cast<std::int32_t>(r.size.width), 0, width);
      const std::int32_t y1 = std::clamp(r.y + static_cast<std::int32_t>(r.size.height), 0, height);
      if (x1 - x0 < 2 || y1 - y0 < 2) continue;
      const vk::ImageBlit blit(
          {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
          {vk::Offset3D(0, 0, 0), vk::Offset3D(static_cast<std::int32_t>(tex.extent.width),
                                               static_cast<std::int32_t>(tex.extent.height), 1)},
          {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {vk::Offset3D(x0, y0, 0), vk::Offset3D(x1, y1, 1)});
      cmd.blitImage(*tex.image.image, vk::ImageLayout::eTransferSrcOptimal, target_image,
                    vk::ImageLayout::eTransferDstOptimal, blit, vk::Filter::eLinear);
    }
  }
  if (view.screenshot) {
    image_barrier(cmd, target_image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferSrcOptimal,
                  A::eTransferWrite, A::eTransferRead, S::eTransfer, S::eTransfer);
    const vk::BufferImageCopy region(0, 0, 0, {vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {0, 0, 0},
                                     vk::Extent3D(target.extent, 1));
    cmd.copyImageToBuffer(target_image, vk::ImageLayout::eTransferSrcOptimal, *screenshot_.buffer, region);
    const vk::BufferMemoryBarrier to_host(A::eTransferWrite, A::eHostRead, VK_QUEUE_FAMILY_IGNORED,
                                          VK_QUEUE_FAMILY_IGNORED, *screenshot_.buffer, 0, VK_WHOLE_SIZE);
    cmd.pipelineBarrier(S::eTransfer, S::eHost, {}, {}, to_host, {});
    image_barrier(cmd, target_image, vk::ImageLayout::eTransferSrcOptimal, vk::ImageLayout::ePresentSrcKHR,
                  A::eTransferRead, {}, S::eTransfer, S::eBottomOfPipe);
  } else if (blit_cameras) {
    image_barrier(cmd, target_image, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::ePresentSrcKHR,
                  A::eTransferWrite, {}, S::eTransfer, S::eBottomOfPipe);
  }
  cmd.end();
}

void ViewRenderer::save_screenshot(const std::filesystem::path& path, vk::Extent2D extent, vk::Format format) const {
  const cv::Mat raw(static_cast<int>(extent.height), static_cast<int>(extent.width), CV_8UC4, screenshot_.mapped);
  cv::Mat bgr;
  cv::cvtColor(raw, bgr, format == vk::Format::eB8G8R8A8Unorm ? cv::COLOR_BGRA2BGR : cv::COLOR_RGBA2BGR);
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", bgr, bytes)) throw std::runtime_error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace sb::viewer
