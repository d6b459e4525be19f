//===- integrator.h - light transport ----------------------------*- C++ -*-===//
//
// Mitsuba's integrators. An integrator turns a camera ray into the values of
// its output channels ("R", "G", "B" for radiance; AOVs and moments add
// more), written once in the DSL against DeviceScene.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/camera.h"
#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/sampler.h"

#include <string>
#include <vector>

namespace luisa::render {

class Integrator : public SceneNode {
public:
  using SceneNode::SceneNode;

  /// The names of the output channels, in order.
  [[nodiscard]] virtual std::vector<std::string> channels() const { return {"R", "G", "B"}; }
  /// --max-depth (Mitsuba's meaning: 1 is what the camera sees directly,
  /// 2 direct lighting); false where the integrator has no depth.
  virtual bool set_max_depth(uint32_t depth) { return false; }
  /// Lines for --explain.
  virtual void explain(std::vector<std::string> &lines) const {}

  /// In a kernel: the channel values for one camera ray.
  virtual void sample(const device::DeviceScene &scene, const device::CameraRay &ray,
                      device::SamplerState &sampler, std::vector<compute::Float> &out) const = 0;
};

} // namespace luisa::render
