//===- thinlens.cpp - a camera with a lens ----------------------------------===//
//
// Mitsuba's `thinlens`: `perspective`'s parameters plus
//
// | parameter | default | |
// |---|---|---|
// | aperture_radius | 1 | radius of the lens, in scene units |
// | focus_distance | 0 | distance to the plane in focus |
//
// Rays start on the lens (a concentric disk sample) and pass through the
// point the pinhole ray reaches on the plane of focus.
//
//===----------------------------------------------------------------------===//

#include "projective.h"

#include "luisa/render/base/warp.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class ThinLensCamera final : public Camera {
public:
  ThinLensCamera(SceneLoader &loader, const Properties &props) : Camera{loader, props} {
    check_no_scale(props, to_world());
    uint2 size = film()->size();
    _fov_x = horizontal_fov(props, double(size.x) / size.y);
    _aperture_radius = static_cast<float>(props.get_float("aperture_radius", 1.0));
    _focus_distance = static_cast<float>(props.get_float("focus_distance", 0.0));
    if (!(_aperture_radius >= 0.f))
      props.error("aperture_radius", "aperture_radius must not be negative");
    if (!(_focus_distance > 0.f))
      props.error("focus_distance", "the thinlens sensor needs a positive focus_distance");
  }

  [[nodiscard]] bool needs_aperture_sample() const noexcept override { return true; }
  /// The pinhole's: footprints ignore the blur of defocus.
  [[nodiscard]] PixelStep pixel_step() const noexcept override {
    return {0.f, pinhole_pixel_step(_fov_x, film()->size())};
  }
  [[nodiscard]] std::string describe() const override {
    return "thinlens, horizontal fov " + std::to_string(_fov_x) + " degrees, aperture " +
           std::to_string(_aperture_radius) + ", focus " + std::to_string(_focus_distance);
  }

  device::CameraRay generate_ray(Expr<float2> f, Expr<float2> aperture) const override {
    Float3 d = pinhole_direction(f, _fov_x, film()->size());
    Float3 lens = make_float3(device::square_to_uniform_disk_concentric(aperture), 0.f) * _aperture_radius;
    Float3 focus = d * (_focus_distance / d.z);
    Float3 local = normalize(focus - lens);
    float4x4 m = to_world().to_float4x4();
    Float4x4 camera_to_world = m;
    Float3 origin = (camera_to_world * make_float4(lens, 1.f)).xyz();
    Float3 direction = (camera_to_world * make_float4(local, 0.f)).xyz();
    Float inv_z = 1.f / local.z;
    Float near_t = near_clip() * inv_z, far_t = far_clip() * inv_z;
    device::CameraRay ray;
    ray.ray = make_ray(origin + direction * near_t, direction, 0.f, far_t - near_t);
    ray.weight = 1.f;
    return ray;
  }

private:
  double _fov_x;
  float _aperture_radius, _focus_distance;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SENSOR, "thinlens", luisa::render::ThinLensCamera)
