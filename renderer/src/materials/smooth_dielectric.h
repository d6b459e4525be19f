//===- smooth_dielectric.h - what dielectric and thindielectric read -*- C++ -*-===//
//
// Both plugins take an IOR pair and two clamped factors (Mitsuba's int_ior,
// ext_ior, specular_reflectance, specular_transmittance) and differ only in
// their BSDF: `Closure`, constructed from (eta, reflectance, transmittance),
// with its lobe flags as `Closure::lobes`.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "ior.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"

#include <memory>

namespace luisa::render {

template <typename Closure>
class SmoothDielectricMaterial final : public Material {
public:
  SmoothDielectricMaterial(SceneLoader &loader, const Properties &props) : Material{props} {
    double int_ior = load_ior(props, "int_ior", "bk7");
    double ext_ior = load_ior(props, "ext_ior", "air");
    _eta = static_cast<float>(int_ior) / static_cast<float>(ext_ior);
    _reflectance = loader.load_texture(props, "specular_reflectance", float3{1.f, 1.f, 1.f});
    _transmittance = loader.load_texture(props, "specular_transmittance", float3{1.f, 1.f, 1.f});
  }

  [[nodiscard]] uint32_t flags() const noexcept override { return Closure::lobes; }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(_eta);
    encoder.write_texture(_reflectance);
    encoder.write_texture(_transmittance);
  }
  std::unique_ptr<device::BSDF> closure(device::ParameterReader &parameters,
                                        const device::SurfaceInteraction &it,
                                        const device::SampledWavelengths &swl,
                                        const device::DeviceScene &scene) const override {
    compute::Float eta = parameters.read_float();
    compute::Float3 reflectance =
        compute::clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    compute::Float3 transmittance =
        compute::clamp(scene.evaluate_texture(parameters.read_texture(), it, swl).xyz(), 0.f, 1.f);
    return std::make_unique<Closure>(eta, reflectance, transmittance);
  }

private:
  float _eta = 1.f;
  const Texture *_reflectance = nullptr, *_transmittance = nullptr;
};

} // namespace luisa::render
