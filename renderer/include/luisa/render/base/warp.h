//===- warp.h - warps and Fresnel terms the plugins share -------*- C++ -*-===//
#pragma once

#include <luisa/dsl/syntax.h>

namespace luisa::render::device {

/// Shirley and Chiu's concentric mapping of [0, 1)^2 to the unit disk.
[[nodiscard]] compute::Float2 square_to_uniform_disk_concentric(compute::Expr<float2> u);
/// Malley's method: the concentric disk lifted to the hemisphere (pdf cos / pi).
[[nodiscard]] compute::Float3 square_to_cosine_hemisphere(compute::Expr<float2> u);
/// Unpolarized Fresnel reflectance of a conductor with complex IOR eta + i k
/// per channel (Mitsuba's fresnel_conductor).
[[nodiscard]] compute::Float3 fresnel_conductor(compute::Expr<float> cos_theta_i,
                                                compute::Expr<float3> eta,
                                                compute::Expr<float3> k);

} // namespace luisa::render::device
