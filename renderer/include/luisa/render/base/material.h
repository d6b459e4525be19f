//===- material.h - BSDFs ---------------------------------------*- C++ -*-===//
//
// A Material (Mitsuba's `bsdf` plugins) makes a BSDF closure at a surface
// point; the closure offers evaluate / sample / pdf in the local shading
// frame and nothing else, so that integrators compose BSDF and light
// sampling themselves and a BSDF can be tested on its own.
//
// Conventions (Mitsuba's): `wi` is the direction towards the previous path
// vertex, `wo` the sampled (or light) direction, both local with the
// shading normal as +z; evaluate returns f(wi, wo) |cos theta_o|; a sample's
// weight is evaluate / pdf (for delta lobes, the weight alone).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/interaction.h"
#include "luisa/render/base/parameters.h"
#include "luisa/render/base/spectrum.h"

#include <memory>
#include <string>

namespace luisa::render {

/// Lobe flags, as Mitsuba's BSDFFlags.
namespace bsdf_flags {
inline constexpr uint32_t NONE = 0u;
inline constexpr uint32_t DIFFUSE_REFLECTION = 1u << 0;
inline constexpr uint32_t DIFFUSE_TRANSMISSION = 1u << 1;
inline constexpr uint32_t GLOSSY_REFLECTION = 1u << 2;
inline constexpr uint32_t GLOSSY_TRANSMISSION = 1u << 3;
inline constexpr uint32_t DELTA_REFLECTION = 1u << 4;
inline constexpr uint32_t DELTA_TRANSMISSION = 1u << 5;
inline constexpr uint32_t NULL_TRANSMISSION = 1u << 6;
inline constexpr uint32_t REFLECTION = DIFFUSE_REFLECTION | GLOSSY_REFLECTION | DELTA_REFLECTION;
inline constexpr uint32_t TRANSMISSION =
    DIFFUSE_TRANSMISSION | GLOSSY_TRANSMISSION | DELTA_TRANSMISSION | NULL_TRANSMISSION;
inline constexpr uint32_t DIFFUSE = DIFFUSE_REFLECTION | DIFFUSE_TRANSMISSION;
inline constexpr uint32_t GLOSSY = GLOSSY_REFLECTION | GLOSSY_TRANSMISSION;
inline constexpr uint32_t SMOOTH = DIFFUSE | GLOSSY;
inline constexpr uint32_t DELTA = DELTA_REFLECTION | DELTA_TRANSMISSION | NULL_TRANSMISSION;
} // namespace bsdf_flags

/// "diffuse reflection, delta reflection" for --explain.
[[nodiscard]] std::string describe_bsdf_flags(uint32_t flags);

enum class TransportMode { RADIANCE, IMPORTANCE };

namespace device {

class DeviceScene;

struct BSDFSample {
  Float3 wo;
  Float pdf;
  /// The relative IOR along the sampled direction (1 for reflection).
  Float eta;
  /// The bsdf_flags lobe that was sampled.
  UInt lobe;
  /// evaluate / pdf, or for a delta lobe its weight.
  Float3 weight;
};

class BSDF {
public:
  virtual ~BSDF() = default;
  /// The union of the lobes this closure may have (host-known).
  [[nodiscard]] virtual uint32_t flags() const noexcept = 0;
  [[nodiscard]] virtual Float3 evaluate(Expr<float3> wi, Expr<float3> wo,
                                        TransportMode mode) const = 0;
  [[nodiscard]] virtual Float pdf(Expr<float3> wi, Expr<float3> wo, TransportMode mode) const = 0;
  [[nodiscard]] virtual BSDFSample sample(Expr<float3> wi, Expr<float> u_lobe, Expr<float2> u,
                                          TransportMode mode) const = 0;
  /// The diffuse reflectance (the `albedo` AOV), black where there is none.
  [[nodiscard]] virtual Float3 albedo() const = 0;
};

} // namespace device

class Material : public SceneNode {
public:
  using SceneNode::SceneNode;

  [[nodiscard]] virtual uint32_t flags() const noexcept = 0;
  /// Instances with one model share kernel code: the plugin name, with the
  /// models of nested materials ("twosided(diffuse)").
  [[nodiscard]] virtual std::string model() const { return plugin(); }
  virtual void encode(ParameterEncoder &encoder) const = 0;
  /// In a kernel: the closure at `it`, reading this material's parameters.
  [[nodiscard]] virtual std::unique_ptr<device::BSDF>
  closure(device::ParameterReader &parameters, const device::SurfaceInteraction &it,
          const device::SampledWavelengths &swl, const device::DeviceScene &scene) const = 0;
};

} // namespace luisa::render
