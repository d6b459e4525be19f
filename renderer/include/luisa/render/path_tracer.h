//===- path_tracer.h - the first-light megakernel path tracer ---*- C++ -*-===//
//
//   Context context{argv[0]};
//   Device device = context.create_device("cpu");
//   Stream stream = device.create_stream();
//   PathTracer tracer{device, cornell_box(), RenderOptions{}};
//   RenderResult image = tracer.render(stream);
//
// One kernel, recorded with the DSL for the scene at hand, traces a path per
// pixel and sample: next-event estimation of the area lights with multiple
// importance sampling (power heuristic), Russian roulette, materials through
// a Polymorphic dispatch over the material models the scene uses only.
// Intersection is brute force over the triangles until the Accel issue
// lands. See docs/renderer.md.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/scene.h"

#include <luisa/runtime/device.h>
#include <luisa/runtime/stream.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace luisa::render {

enum class PixelFilter {
  BOX,      // uniform over the pixel
  GAUSSIAN, // standard deviation 0.5 pixel, truncated at 1.5 pixels
};

struct RenderOptions {
  uint2 resolution{256u, 256u};
  uint32_t spp = 64;
  /// The most surface interactions on a path: 1 renders direct lighting.
  uint32_t max_depth = 8;
  /// Russian roulette starts after this many interactions.
  uint32_t rr_depth = 3;
  PixelFilter filter = PixelFilter::BOX;
  uint32_t seed = 0;
  /// Compile the render kernel with the backends' bounds checks (a
  /// debugging aid: its accesses are tested; on lavapipe they cost a fifth
  /// of the throughput).
  bool bounds_checks = false;
};

struct RenderResult {
  uint2 resolution;
  uint32_t spp = 0;
  /// Per pixel, row-major from the top: the mean of the samples (w = 1).
  std::vector<float4> mean;
  /// Per pixel: the sample variance of one sample (rgb; w = 0). The
  /// variance of `mean` is this divided by `spp`.
  std::vector<float4> variance;
  /// Samples that came out NaN or infinite; they are counted and dropped,
  /// never accumulated.
  uint64_t nonfinite_samples = 0;
  /// Wall time of the rendering passes (not of the compilation).
  double seconds = 0.0;
};

class PathTracer {
public:
  PathTracer(compute::Device &device, const Scene &scene, RenderOptions options);
  ~PathTracer();
  PathTracer(const PathTracer &) = delete;
  PathTracer &operator=(const PathTracer &) = delete;

  /// Renders `spp` samples per pixel, one pass of one sample at a time;
  /// `progress(done, total)` is called after each pass.
  RenderResult render(compute::Stream &stream,
                      const std::function<void(uint32_t, uint32_t)> &progress = {});

  /// What the kernel was specialized to, one line each (--explain).
  [[nodiscard]] const std::vector<std::string> &explanation() const noexcept;
  /// Seconds spent recording and compiling the kernel.
  [[nodiscard]] double compile_seconds() const noexcept;

private:
  struct Impl;
  std::unique_ptr<Impl> _impl;
};

} // namespace luisa::render
