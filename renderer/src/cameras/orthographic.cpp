//===- orthographic.cpp - parallel projection --------------------------------===//
//
// Mitsuba's `orthographic`: the film covers camera-space x in [-1, 1] and y
// in [-1/aspect, 1/aspect]; `to_world` (scale allowed) sizes and places it.
// `near_clip` and `far_clip` as for the other sensors.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/camera.h"
#include "luisa/render/base/scene.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

class OrthographicCamera final : public Camera {
public:
  using Camera::Camera;

  [[nodiscard]] std::string describe() const override { return "orthographic"; }

  /// Camera-space x spans [-1, 1] over the film's width.
  [[nodiscard]] PixelStep pixel_step() const noexcept override {
    float4x4 m = to_world().to_float4x4();
    float scale = std::sqrt(m[0].x * m[0].x + m[0].y * m[0].y + m[0].z * m[0].z);
    return {2.f * scale / float(film()->size().x), 0.f};
  }

  device::CameraRay generate_ray(Expr<float2> f, Expr<float2>) const override {
    uint2 size = film()->size();
    float aspect = float(size.x) / float(size.y);
    float4x4 m = to_world().to_float4x4();
    Float4x4 camera_to_world = m;
    Float3 local = make_float3(1.f - 2.f * f.x, (1.f - 2.f * f.y) / aspect, 0.f);
    Float3 origin = (camera_to_world * make_float4(local, 1.f)).xyz();
    Float3 direction = normalize((camera_to_world * make_float4(0.f, 0.f, 1.f, 0.f)).xyz());
    device::CameraRay ray;
    ray.ray = make_ray(origin + direction * near_clip(), direction, 0.f, far_clip() - near_clip());
    ray.weight = 1.f;
    return ray;
  }
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SENSOR, "orthographic", luisa::render::OrthographicCamera)
