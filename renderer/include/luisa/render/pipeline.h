//===- pipeline.h - rendering a scene on a device ---------------*- C++ -*-===//
//
//   Context context{argv[0]};
//   Device device = context.create_device("cpu");
//   std::unique_ptr<Scene> scene = Scene::load("cbox.xml");
//   Pipeline pipeline{device, *scene, RenderOptions{}};
//   RenderResult result = pipeline.render(stream);
//
// The pipeline builds the device scene once (meshes and analytic shapes in
// an Accel, per-instance records, plugin parameters as words, textures and
// mesh attributes in a bindless array) and records one megakernel from the
// plugins the scene uses: the camera, sampler and integrator of the scene,
// and dispatches over the material, texture, light and geometry models that
// occur. docs/renderer.md.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene.h"

#include <luisa/runtime/device.h>
#include <luisa/runtime/stream.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace luisa::render {

/// Command-line overrides of what the scene file says.
struct RenderOptions {
  std::optional<uint2> resolution;
  std::optional<uint32_t> spp;
  /// Mitsuba's max_depth (1: emitters seen directly, 2: direct lighting).
  std::optional<uint32_t> max_depth;
  std::optional<uint32_t> seed;
  /// "uniform" (Mitsuba's choice) or "power".
  std::string light_sampler = "uniform";
  /// Also accumulate the second moment of the integrator's channels
  /// (RenderResult::variance), as if wrapped in a `moment` integrator.
  bool moments = false;
  /// Compile with the backends' bounds checks (a debugging aid).
  bool bounds_checks = false;
  /// Build the device scene but record no render kernel: for tests that
  /// record kernels of their own against Pipeline::device_scene().
  bool device_scene_only = false;
};

struct RenderResult {
  uint2 resolution; // the crop window's size
  uint32_t spp = 0;
  std::vector<std::string> channels;
  /// Per pixel (row-major from the top of the crop window), the channels in
  /// order: the weighted mean of the samples.
  std::vector<float> pixels;
  /// With RenderOptions::moments: per pixel and channel, the sample variance
  /// of one sample (Mitsuba's moment integrator: m2 - mean^2).
  std::vector<float> variance;
  /// Samples that came out NaN or infinite: counted, never accumulated.
  uint64_t nonfinite_samples = 0;
  /// Wall time of the sample passes (not of building or compiling).
  double seconds = 0.0;

  [[nodiscard]] size_t pixel_count() const noexcept {
    return size_t(resolution.x) * resolution.y;
  }
  [[nodiscard]] size_t channel_index(std::string_view name) const;
  /// Three channels starting at `first` (w = 1), one float4 per pixel.
  [[nodiscard]] std::vector<float4> rgb(size_t first = 0) const;
  [[nodiscard]] std::vector<float4> rgb_variance(size_t first = 0) const;
};

class Pipeline {
public:
  Pipeline(compute::Device &device, Scene &scene, const RenderOptions &options = {});
  ~Pipeline();
  Pipeline(const Pipeline &) = delete;
  Pipeline &operator=(const Pipeline &) = delete;

  /// Renders the sampler's sample count; `progress(done, total)` after each
  /// pass.
  RenderResult render(compute::Stream &stream,
                      const std::function<void(uint32_t, uint32_t)> &progress = {});

  /// The device scene, for recording kernels of one's own against it (the
  /// BSDF and light tests do); valid while the pipeline lives.
  [[nodiscard]] const device::DeviceScene &device_scene() const noexcept;
  /// The material table's index of a material the scene's shapes use
  /// (SurfaceInteraction::material), or ~0u.
  [[nodiscard]] uint32_t material_index(const Material *material) const noexcept;

  /// What was built and compiled, one line each (--explain).
  [[nodiscard]] const std::vector<std::string> &explanation() const noexcept;
  /// What the scene probably did not mean (no emitters, ...).
  [[nodiscard]] const std::vector<std::string> &warnings() const noexcept;
  [[nodiscard]] double build_seconds() const noexcept;
  [[nodiscard]] double compile_seconds() const noexcept;
  /// Bytes of device buffers the scene occupies.
  [[nodiscard]] size_t device_bytes() const noexcept;

private:
  struct Impl;
  std::unique_ptr<Impl> _impl;
};

} // namespace luisa::render
