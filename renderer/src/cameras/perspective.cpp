//===- perspective.cpp - the pinhole camera ---------------------------------===//
//
// Mitsuba's `perspective`:
//
// | parameter | default | |
// |---|---|---|
// | fov, fov_axis | -, x | field of view in degrees, along x, y, diagonal, smaller or larger |
// | focal_length | 50mm | instead of fov (35 mm equivalent) |
// | principal_point_offset_x/_y | 0 | shift of the optical centre, in film widths/heights |
// | near_clip, far_clip | 0.01, 10000 | |
// | to_world | identity | rotation and translation only |
//
//===----------------------------------------------------------------------===//

#include "projective.h"

#include <cmath>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

class PerspectiveCamera final : public Camera {
public:
  PerspectiveCamera(SceneLoader &loader, const Properties &props) : Camera{loader, props} {
    check_no_scale(props, to_world());
    uint2 size = film()->size();
    _fov_x = horizontal_fov(props, double(size.x) / size.y);
    _principal_point = float2{static_cast<float>(props.get_float("principal_point_offset_x", 0.0)),
                              static_cast<float>(props.get_float("principal_point_offset_y", 0.0))};
    (void)props.get_float("focus_distance", 0.0); // read by Mitsuba's projective base only
  }

  [[nodiscard]] PixelStep pixel_step() const noexcept override {
    return {0.f, pinhole_pixel_step(_fov_x, film()->size())};
  }

  [[nodiscard]] std::string describe() const override {
    return "perspective, horizontal fov " + std::to_string(_fov_x) + " degrees";
  }

  device::CameraRay generate_ray(Expr<float2> film_position, Expr<float2>) const override {
    Float2 f = film_position + make_float2(_principal_point.x, _principal_point.y);
    Float3 d = pinhole_direction(f, _fov_x, film()->size());
    float4x4 m = to_world().to_float4x4();
    Float4x4 camera_to_world = m;
    Float3 direction = (camera_to_world * make_float4(d, 0.f)).xyz();
    Float3 origin = make_float3(m[3].x, m[3].y, m[3].z);
    Float inv_z = 1.f / d.z;
    Float near_t = near_clip() * inv_z, far_t = far_clip() * inv_z;
    device::CameraRay ray;
    ray.ray = make_ray(origin + direction * near_t, direction, 0.f, far_t - near_t);
    ray.weight = 1.f;
    return ray;
  }

private:
  double _fov_x;
  float2 _principal_point;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(SENSOR, "perspective", luisa::render::PerspectiveCamera)
