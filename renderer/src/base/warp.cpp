//===- warp.cpp - warps and Fresnel terms the plugins share -----------------===//

#include "luisa/render/base/warp.h"

#include <numbers>

namespace luisa::render::device {

using namespace luisa::compute;

Float2 square_to_uniform_disk_concentric(Expr<float2> u) {
  constexpr float pi = std::numbers::pi_v<float>;
  Float2 o = 2.f * u - 1.f;
  Bool first = abs(o.x) > abs(o.y);
  Float r = ite(first, o.x, o.y);
  Float theta = ite(first, (pi / 4.f) * (o.y / o.x), (pi / 2.f) - (pi / 4.f) * (o.x / o.y));
  theta = ite(o.x == 0.f & o.y == 0.f, 0.f, theta);
  return make_float2(r * cos(theta), r * sin(theta));
}

Float3 square_to_cosine_hemisphere(Expr<float2> u) {
  Float2 p = square_to_uniform_disk_concentric(u);
  Float z = sqrt(max(1.f - dot(p, p), 0.f));
  return make_float3(p, z);
}

Float3 fresnel_conductor(Expr<float> cos_theta_i, Expr<float3> eta, Expr<float3> k) {
  // Moeller, "Optics" (1988), as Mitsuba and pbrt-v3 write it.
  Float cos2 = cos_theta_i * cos_theta_i;
  Float sin2 = 1.f - cos2;
  Float sin4 = sin2 * sin2;
  Float3 temp_1 = eta * eta - k * k - sin2;
  Float3 a2pb2 = sqrt(max(temp_1 * temp_1 + 4.f * k * k * eta * eta, 0.f));
  Float3 a = sqrt(max(0.5f * (a2pb2 + temp_1), 0.f));
  Float3 term_1 = a2pb2 + cos2;
  Float3 term_2 = 2.f * cos_theta_i * a;
  Float3 r_s = (term_1 - term_2) / (term_1 + term_2);
  Float3 term_3 = a2pb2 * cos2 + sin4;
  Float3 term_4 = term_2 * sin2;
  Float3 r_p = r_s * (term_3 - term_4) / (term_3 + term_4);
  return 0.5f * (r_s + r_p);
}

} // namespace luisa::render::device
