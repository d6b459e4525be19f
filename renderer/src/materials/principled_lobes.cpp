//===- principled_lobes.cpp - what principled and principledthin share ------===//

#include "principled_lobes.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/texture.h"

#include <numbers>

namespace luisa::render {

bool principled_lobe_given(const Properties &props, std::string_view name) {
  const Property *p = props.find(name);
  if (!p)
    return false;
  return p->type() != PropertyType::FLOAT || std::get<double>(p->value) != 0.0;
}

bool LobeParameters::add(SceneLoader &loader, const Properties &props, const char *name,
                         std::optional<bool> compiled) {
  bool given = principled_lobe_given(props, name);
  bool on = compiled.value_or(given);
  _entries.push_back({name, on, !compiled && given, ScalarParameter{loader, props, name, 0.f}});
  return on;
}

std::string LobeParameters::model() const {
  std::string m;
  for (const Entry &e : _entries)
    if (e.given)
      m += (m.empty() ? "" : ",") + std::string{e.name};
  return m;
}

void LobeParameters::encode(ParameterEncoder &encoder) const {
  for (const Entry &e : _entries)
    if (e.compiled)
      e.parameter.encode(encoder);
}

float load_sampling_rate(const Properties &props, std::string_view name) {
  double rate = props.get_float(name, 1.0);
  if (!(rate >= 0.0) || !std::isfinite(rate))
    props.error(name, "a sampling rate must be a finite number >= 0, not " + std::to_string(rate));
  return static_cast<float>(rate);
}

namespace device {

namespace {
constexpr float pi = std::numbers::pi_v<float>;
} // namespace

Float schlick_weight(Expr<float> cos_theta) {
  Float m = clamp(1.f - cos_theta, 0.f, 1.f);
  Float m2 = m * m;
  return m2 * m2 * m;
}

Float schlick_fresnel_weight(Expr<float> cos_theta_i, Expr<float> eta) {
  Float eta_it = ite(cos_theta_i >= 0.f, eta, 1.f / eta);
  Float eta_ti = 1.f / eta_it;
  Float cos_t2 = 1.f - (1.f - cos_theta_i * cos_theta_i) * eta_ti * eta_ti;
  Float cos_t = sqrt(max(cos_t2, 0.f));
  return ite(eta_it > 1.f, schlick_weight(abs(cos_theta_i)), schlick_weight(cos_t));
}

Float schlick_r0(Expr<float> eta) {
  Float r = (eta - 1.f) / (eta + 1.f);
  return r * r;
}

Float2 principled_alpha(Expr<float> anisotropic, Expr<float> roughness, bool has_anisotropic) {
  Float r2 = roughness * roughness;
  if (!has_anisotropic) {
    Float a = max(r2, 1e-3f);
    return make_float2(a, a);
  }
  Float aspect = sqrt(1.f - 0.9f * anisotropic);
  return make_float2(max(r2 / aspect, 1e-3f), max(r2 * aspect, 1e-3f));
}

Bool facet_agrees(Expr<float3> m, Expr<float3> wi, Expr<float3> wo, Expr<float> cos_theta_i,
                  bool reflection) {
  Float3 oriented = ite(cos_theta_i >= 0.f, m, -m);
  Float wo_side = dot(wo, oriented);
  return dot(wi, oriented) > 0.f & (reflection ? wo_side > 0.f : wo_side < 0.f);
}

Float Gtr1Distribution::D(Expr<float3> m) const {
  Float cos2 = m.z * m.z;
  Float a2 = _alpha * _alpha;
  Float result = (a2 - 1.f) / (pi * log(a2) * (1.f + (a2 - 1.f) * cos2));
  return ite(result * m.z > 1e-20f, result, 0.f);
}

Float Gtr1Distribution::pdf(Expr<float3> m) const {
  return ite(m.z < 0.f, 0.f, m.z * D(m));
}

Float3 Gtr1Distribution::sample(Expr<float2> u) const {
  Float phi = (2.f * pi) * u.x;
  Float a2 = _alpha * _alpha;
  Float cos2 = (1.f - pow(a2, 1.f - u.y)) / (1.f - a2);
  Float sin_theta = sqrt(max(1.f - cos2, 0.f));
  Float cos_theta = sqrt(max(cos2, 0.f));
  return make_float3(cos(phi) * sin_theta, sin(phi) * sin_theta, cos_theta);
}

namespace {

/// Mitsuba's smith_ggx1 of the clearcoat.
Float smith_ggx1(Expr<float3> v, Expr<float3> m, float alpha) {
  Float cos2 = v.z * v.z;
  Float tan2 = (1.f - cos2) / cos2;
  Float result = 2.f / (1.f + sqrt(1.f + alpha * alpha * tan2));
  result = ite(v.z == 1.f, 1.f, result);
  return ite(dot(v, m) * v.z <= 0.f, 0.f, result);
}

} // namespace

Float clearcoat_g(Expr<float3> wi, Expr<float3> wo, Expr<float3> m, float alpha) {
  return smith_ggx1(wi, m, alpha) * smith_ggx1(wo, m, alpha);
}

Float disney_diffuse(const DisneyDiffuseInputs &in) {
  Float Fo = schlick_weight(in.cos_o), Fi = schlick_weight(in.cos_i);
  Float f_diffuse = (1.f - 0.5f * Fi) * (1.f - 0.5f * Fo);
  Float Rr = 2.f * in.roughness * in.cos_d * in.cos_d;
  Float f_retro = Rr * (Fo + Fi + Fo * Fi * (Rr - 1.f));
  if (!in.has_flatness)
    return f_diffuse + f_retro;
  Float Fss90 = 0.5f * Rr;
  Float Fss = (1.f + (Fss90 - 1.f) * Fo) * (1.f + (Fss90 - 1.f) * Fi);
  Float f_ss = 1.25f * (Fss * (1.f / (in.cos_o + in.cos_i) - 0.5f) + 0.5f);
  Float f_surface = f_diffuse + f_retro;
  return f_surface + (f_ss - f_surface) * in.flatness;
}

Float3 tint_colour(Expr<float3> base_color, Expr<float> lum) {
  return ite(lum > 0.f, base_color / lum, make_float3(1.f));
}

Float3 disney_sheen(Expr<float> cos_d, Expr<float3> base_color, Expr<float> lum,
                    Expr<float> sheen_tint, bool has_sheen_tint) {
  Float Fd = schlick_weight(abs(cos_d));
  if (!has_sheen_tint)
    return make_float3(Fd);
  Float3 tint = tint_colour(base_color, lum);
  return Fd * (make_float3(1.f) + (tint - 1.f) * sheen_tint);
}

} // namespace device
} // namespace luisa::render
