// The peers `bench` measures beside the pipeline's own stages, on the same data: Open3D's ICP
// against ours, OpenCV SGBM against our SGM, OpenCV's DIS optical flow against our motion mask,
// and the GPU FEM solver against the CPU reference (Eigen SimplicialLDLT). Each returns its entry of the bench JSON's
// `peers` (benchmarks/README.md).
#pragma once

#include <nlohmann/json.hpp>

#include <vector>

#include "benchmarks/backend_run.h"
#include "benchmarks/shot_frames.h"

namespace sb::bench {

// Where the ICP peers (and the sweep's ICP) start: 5 mm and 2 degrees off the fitted pose,
// turned about the cloud's centroid (about the camera it would move a stick 3 m away by 10 cm,
// out of ICP's reach).
RigidPose offset_pose(const std::vector<Vec3>& cloud);

// Our ICP (CPU, and GPU where there is a context) against Open3D's point-to-plane
// RegistrationICP: `cpu`'s last measured frame's kept cloud against the shape fitted to it,
// started from offset_pose, with the same distance cut-off and iteration cap.
nlohmann::json icp_peer(const BackendRun& cpu, const StickTemplate& stick, gpu::Context* context, int repeats);

// Stereo on `cpu`'s last measured frame: OpenCV SGBM over the whole image and over the region
// the pipeline matched (the stick's rectangle and depth band), and SGM over that region, the CPU
// reference and (with a context) the GPU stage.
nlohmann::json stereo_peer(const BackendRun& cpu, const LoadedFrames& frames, gpu::Context* context, int repeats);

// Our motion mask (CPU, GPU) against OpenCV's DIS optical flow (PRESET_FAST) on the last two
// left images: DIS gives more (a flow field) but a mask needs only |difference|.
nlohmann::json flow_peer(const LoadedFrames& frames, gpu::Context* context, int repeats);

// The bend step on one frame of the synthetic slap shot's beam model (its peak bend), from rest:
// the CPU reference (Eigen SimplicialLDLT inside Newton) against the GPU solver, capped at
// `gpu_iterations` linear iterations because on lavapipe it runs at seconds per thousand.
nlohmann::json fem_peer(const StickTemplate& stick, gpu::Context* context, int gpu_iterations);

}  // namespace sb::bench
