//===- fresnel.cpp - dielectric interfaces the materials share -------------===//

#include "fresnel.h"

#include <cmath>

namespace luisa::render {

using namespace luisa::compute;

namespace device {

DielectricFresnel fresnel_dielectric(Expr<float> cos_theta_i, Expr<float> eta) {
  Bool outside = cos_theta_i >= 0.f;
  Float rcp_eta = 1.f / eta;
  Float eta_it = ite(outside, eta, rcp_eta);
  Float eta_ti = ite(outside, rcp_eta, eta);
  // Snell's law: the squared cosine of the transmitted direction.
  Float cos_theta_t_sqr = 1.f - (1.f - cos_theta_i * cos_theta_i) * (eta_ti * eta_ti);
  Float cos_i = abs(cos_theta_i);
  Float cos_t = sqrt(max(cos_theta_t_sqr, 0.f));
  // The amplitudes of the reflected s and p waves; under total internal
  // reflection cos_t = 0 and both are +-1.
  Float a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
  Float a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
  Float r = 0.5f * (a_s * a_s + a_p * a_p);
  Bool index_matched = eta == 1.f;
  // Exactly grazing (0 / 0 above) reflects everything, a matched interface nothing.
  r = ite(index_matched, 0.f, ite(cos_i == 0.f, 1.f, r));
  DielectricFresnel f;
  f.F = clamp(r, 0.f, 1.f);
  f.cos_theta_t = ite(outside, -cos_t, cos_t);
  f.eta_it = eta_it;
  f.eta_ti = eta_ti;
  return f;
}

Float3 reflect_local(Expr<float3> wi) { return make_float3(-wi.x, -wi.y, wi.z); }

Float3 refract_local(Expr<float3> wi, Expr<float> cos_theta_t, Expr<float> eta_ti) {
  return make_float3(-eta_ti * wi.x, -eta_ti * wi.y, cos_theta_t);
}

} // namespace device

double fresnel_dielectric_reflectance(double cos_theta_i, double eta) {
  if (eta == 1.0)
    return 0.0;
  double eta_it = cos_theta_i >= 0.0 ? eta : 1.0 / eta;
  double cos_i = std::abs(cos_theta_i);
  if (cos_i == 0.0)
    return 1.0;
  double cos_t_sqr = 1.0 - (1.0 - cos_i * cos_i) / (eta_it * eta_it);
  double cos_t = std::sqrt(std::max(cos_t_sqr, 0.0));
  double a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
  double a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
  return 0.5 * (a_s * a_s + a_p * a_p);
}

double fresnel_diffuse_reflectance(double eta) {
  if (eta == 1.0)
    return 0.0;
  // Below the critical cosine mu_c (eta < 1) light is totally reflected:
  // that part is 2 * integral_0^mu_c mu dmu = mu_c^2. Above it the
  // integrand has a square-root kink at mu_c, which mu = mu_c + (1 - mu_c) s^2
  // removes; Gauss-Legendre on panels then converges fast.
  double mu_c = eta < 1.0 ? std::sqrt(1.0 - eta * eta) : 0.0;
  double total = mu_c * mu_c;
  constexpr int panels = 256;
  // 5-point Gauss-Legendre nodes and weights on [-1, 1].
  constexpr double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                           0.9061798459386640};
  constexpr double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                           0.2369268850561891, 0.2369268850561891};
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    double a = static_cast<double>(p) / panels, b = static_cast<double>(p + 1) / panels;
    for (int i = 0; i < 5; ++i) {
      double s = 0.5 * (a + b) + 0.5 * (b - a) * x[i];
      double mu = mu_c + (1.0 - mu_c) * s * s;
      double jacobian = 2.0 * (1.0 - mu_c) * s;
      sum += 0.5 * (b - a) * w[i] * 2.0 * fresnel_dielectric_reflectance(mu, eta) * mu * jacobian;
    }
  }
  return total + sum;
}

} // namespace luisa::render
