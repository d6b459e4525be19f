//===- area.cpp - emitting shapes -----------------------------------------------===//
//
// Mitsuba's `area`: `radiance` (1; a colour, spectrum or texture), emitted
// from the side the shape's (shading) normal faces. Nested in or referenced
// by a shape. Next-event estimation samples the shape uniformly by area and
// converts to solid angle.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/scene.h"

#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class AreaLight final : public Light {
public:
  AreaLight(SceneLoader &loader, const Properties &props)
      : Light{props}, _shape{loader.area_light_shape()},
        _radiance{loader.load_texture(props, "radiance", float3{1.f, 1.f, 1.f},
                                      SpectrumUsage::EMISSION)} {
    if (!_shape)
      props.error("an 'area' emitter must be nested in or referenced by a <shape>");
  }

  [[nodiscard]] bool is_delta() const noexcept override { return false; }
  [[nodiscard]] const Shape *shape() const noexcept override { return _shape; }
  [[nodiscard]] double power() const override {
    std::vector<ShapeInstance> instances;
    _shape->append_instances(instances, Transform{});
    double area = 0.0;
    for (const ShapeInstance &instance : instances)
      area += instance_area(instance);
    float3 L = _radiance->average();
    return std::numbers::pi * area * luminance(double3{L.x, L.y, L.z});
  }
  void encode(ParameterEncoder &encoder) const override {
    encoder.write(encoder.context().emitter_instance(this));
    encoder.write_texture(_radiance);
  }

  device::LightSample sample(device::ParameterReader &parameters,
                             const device::SurfaceInteraction &ref, Expr<float2> u,
                             const device::SampledWavelengths &swl,
                             const device::DeviceScene &scene) const override {
    UInt instance = parameters.read_uint();
    UInt radiance = parameters.read_texture();
    device::ShapeSample s = scene.sample_shape(instance, u);
    Float3 d = s.p - ref.p;
    Float distance_squared = dot(d, d);
    Float distance = sqrt(distance_squared);
    Float3 wo = d / distance;
    Float cos_light = -dot(s.n, wo);
    device::LightSample result;
    result.wo = wo;
    result.distance = distance;
    result.pdf = ite(cos_light > 0.f & distance_squared > 0.f,
                     s.pdf * distance_squared / cos_light, 0.f);
    device::SurfaceInteraction at;
    at.p = s.p;
    at.ng = s.n;
    at.uv = s.uv;
    at.barycentrics = s.barycentrics;
    at.wi = -wo;
    at.instance = instance;
    at.primitive = s.primitive;
    result.L = ite(result.pdf > 0.f, scene.evaluate_texture(radiance, at, swl).xyz(),
                   make_float3(0.f));
    return result;
  }

  Float3 evaluate(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
                  const device::SampledWavelengths &swl,
                  const device::DeviceScene &scene) const override {
    (void)parameters.read_uint();
    UInt radiance = parameters.read_texture();
    Float3 L = make_float3(0.f);
    $if (dot(it.shading.n, it.wi) > 0.f) {
      L = scene.evaluate_texture(radiance, it, swl).xyz();
    };
    return L;
  }

  Float pdf(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
            Expr<float3> ref_p, const device::DeviceScene &scene) const override {
    UInt instance = parameters.read_uint();
    Float3 d = it.p - ref_p;
    Float distance_squared = dot(d, d);
    Float cos_light = dot(it.shading.n, it.wi);
    return ite(cos_light > 0.f, distance_squared / (cos_light * scene.shape_area(instance)), 0.f);
  }

private:
  const Shape *_shape;
  const Texture *_radiance;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "area", luisa::render::AreaLight)
