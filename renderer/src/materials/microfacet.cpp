//===- microfacet.cpp - GGX and Beckmann microfacet distributions -----------===//

#include "microfacet.h"

#include "fresnel.h"

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/scene.h"

#include <luisa/core/math.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <vector>

namespace luisa::render {

using namespace luisa::compute;

namespace {

// Giles, "Approximating the erfinv function" (GPU Computing Gems, 2011):
// erfinv(x) = x p(w), w = -log(1 - x^2), single-precision coefficients of
// the central (w < 5) and tail polynomials, highest power first.
constexpr float giles_central[] = {2.81022636e-08f,  3.43273939e-07f, -3.5233877e-06f,
                                   -4.39150654e-06f, 0.00021858087f,  -0.00125372503f,
                                   -0.00417768164f,  0.246640727f,    1.50140941f};
constexpr float giles_tail[] = {-0.000200214257f, 0.000100950558f, 0.00134934322f,
                                -0.00367342844f,  0.00573950773f,  -0.0076224613f,
                                0.00943887047f,   1.00167406f,     2.83297682f};

} // namespace

std::string_view microfacet_type_name(MicrofacetType type) noexcept {
  return type == MicrofacetType::GGX ? "ggx" : "beckmann";
}

std::string MicrofacetParameters::model() const {
  std::string s{microfacet_type_name(type)};
  if (anisotropic())
    s += ", anisotropic";
  if (!sample_visible)
    s += ", all normals";
  return s;
}

MicrofacetType load_microfacet_type(const Properties &props) {
  std::string name = props.get_string("distribution", "beckmann");
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "beckmann")
    return MicrofacetType::BECKMANN;
  if (lower == "ggx")
    return MicrofacetType::GGX;
  props.error("distribution", "property 'distribution' of " + props.desc().describe() + " is '" +
                                  name + "'; valid choices: 'beckmann', 'ggx'");
}

MicrofacetParameters load_microfacet(SceneLoader &loader, const Properties &props) {
  MicrofacetParameters p;
  p.type = load_microfacet_type(props);
  p.sample_visible = props.get_bool("sample_visible", true);
  bool has_u = props.has("alpha_u"), has_v = props.has("alpha_v");
  if (has_u || has_v) {
    if (!has_u || !has_v)
      props.error(has_u ? "alpha_u" : "alpha_v",
                  "give both 'alpha_u' and 'alpha_v' (or 'alpha' alone)");
    if (props.has("alpha"))
      props.error("alpha", "give either 'alpha' or 'alpha_u' and 'alpha_v', not both");
    p.alpha_u = loader.load_texture(props, "alpha_u", std::nullopt, SpectrumUsage::UNBOUNDED);
    p.alpha_v = loader.load_texture(props, "alpha_v", std::nullopt, SpectrumUsage::UNBOUNDED);
  } else {
    p.alpha_u = p.alpha_v =
        loader.load_texture(props, "alpha", float3{0.1f, 0.1f, 0.1f}, SpectrumUsage::UNBOUNDED);
  }
  return p;
}

namespace device {

namespace {

constexpr float pi = std::numbers::pi_v<float>;
constexpr float inv_sqrt_pi = 0.5641895835477563f;

Float sqr(Expr<float> x) { return x * x; }

} // namespace

Float erf(Expr<float> x) {
  Float z = abs(x);
  Float z2 = z * z;
  // |x| < 1: the Maclaurin series sum (-1)^n x^(2n+1) / (n! (2n+1)) to
  // n = 11 (truncation below 2e-9).
  Float series = 0.f;
  double factorial = 39916800.0; // 11!
  for (int n = 11; n >= 0; --n) {
    series = static_cast<float>((n % 2 ? -1.0 : 1.0) / (factorial * (2 * n + 1))) + series * z2;
    factorial /= n > 0 ? n : 1;
  }
  Float small = (2.f * inv_sqrt_pi) * z * series;
  // |x| >= 1: erfc by the Chebyshev fit of Press et al. (Numerical Recipes,
  // erfcc; fractional error below 1.2e-7).
  Float t = 1.f / (1.f + 0.5f * z);
  Float p = 0.17087277f;
  constexpr float c[] = {-1.26551223f, 1.00002368f, 0.37409196f,  0.09678418f, -0.18628806f,
                         0.27886807f,  -1.13520398f, 1.48851587f, -0.82215223f};
  for (int i = 8; i >= 0; --i)
    p = c[i] + p * t;
  Float large = 1.f - t * exp(p - z2);
  return copysign(ite(z < 1.f, small, large), x);
}

Float erfinv(Expr<float> x) {
  Float w = -log((1.f - x) * (1.f + x));
  Float p = giles_central[0];
  for (int i = 1; i < 9; ++i)
    p = giles_central[i] + p * (w - 2.5f);
  Float q = giles_tail[0];
  for (int i = 1; i < 9; ++i)
    q = giles_tail[i] + q * (sqrt(w) - 3.f);
  return ite(w < 5.f, p, q) * x;
}

MicrofacetDistribution::MicrofacetDistribution(MicrofacetType type, Expr<float> alpha_u,
                                               Expr<float> alpha_v, bool sample_visible)
    : _type{type}, _sample_visible{sample_visible},
      // max() takes the number where alpha is NaN (IEEE maxNum).
      _alpha_u{max(alpha_u, min_microfacet_alpha)}, _alpha_v{max(alpha_v, min_microfacet_alpha)} {}

void MicrofacetDistribution::scale_alpha(Expr<float> factor) {
  _alpha_u = _alpha_u * factor;
  _alpha_v = _alpha_v * factor;
}

Float MicrofacetDistribution::D(Expr<float3> m) const {
  Float cos2 = m.z * m.z;
  Float r2 = sqr(m.x / _alpha_u) + sqr(m.y / _alpha_v);
  Float result;
  if (_type == MicrofacetType::BECKMANN)
    result = exp(-r2 / cos2) / (pi * _alpha_u * _alpha_v * cos2 * cos2);
  else
    result = 1.f / (pi * _alpha_u * _alpha_v * sqr(r2 + cos2));
  // Mitsuba's cut-off keeps the far tails (and 0 / 0 at the horizon) out of
  // the models built on D.
  return ite(m.z > 0.f & result * m.z > 1e-20f, result, 0.f);
}

Float MicrofacetDistribution::smith_g1(Expr<float3> v, Expr<float3> m) const {
  Float xy2 = sqr(_alpha_u * v.x) + sqr(_alpha_v * v.y);
  Float tan2 = xy2 / sqr(v.z); // alpha^2 tan^2 theta_v
  Float result;
  if (_type == MicrofacetType::BECKMANN) {
    // a = 1 / (alpha tan theta); a = 0 (grazing) gives 2 / inf = 0.
    Float a = abs(v.z) * rsqrt(xy2);
    result = 2.f / (1.f + erf(a) + exp(-a * a) * inv_sqrt_pi / a);
  } else {
    result = 2.f / (1.f + sqrt(1.f + tan2));
  }
  result = ite(xy2 == 0.f, 1.f, result);
  // A facet is seen from its front only, and from the macro-surface's side.
  return ite(dot(v, m) * v.z > 0.f, result, 0.f);
}

Float MicrofacetDistribution::G(Expr<float3> wi, Expr<float3> wo, Expr<float3> m) const {
  return smith_g1(wi, m) * smith_g1(wo, m);
}

Float MicrofacetDistribution::pdf(Expr<float3> wi, Expr<float3> m) const {
  if (_sample_visible)
    return ite(wi.z > 0.f, smith_g1(wi, m) * abs(dot(wi, m)) * D(m) / wi.z, 0.f);
  return D(m) * m.z;
}

Float3 MicrofacetDistribution::sample(Expr<float3> wi, Expr<float2> u) const {
  if (!_sample_visible)
    return sample_all(u);
  return _type == MicrofacetType::GGX ? sample_visible_ggx(wi, u) : sample_visible_beckmann(wi, u);
}

Float3 MicrofacetDistribution::sample_visible_ggx(Expr<float3> wi, Expr<float2> u) const {
  // Heitz 2018: in the configuration stretched to alpha = 1 the visible
  // normals are uniform on the projected hemisphere seen from vh.
  Float3 vh = normalize(make_float3(_alpha_u * wi.x, _alpha_v * wi.y, wi.z));
  Float len2 = vh.x * vh.x + vh.y * vh.y;
  Float3 t1 = ite(len2 > 0.f, make_float3(-vh.y, vh.x, 0.f) * rsqrt(len2),
                  make_float3(1.f, 0.f, 0.f));
  Float3 t2 = cross(vh, t1);
  Float r = sqrt(u.x);
  Float phi = (2.f * pi) * u.y;
  Float p1 = r * cos(phi);
  Float p2 = r * sin(phi);
  // The half disk behind vh's horizon shrinks with its projection.
  Float s = 0.5f * (1.f + vh.z);
  p2 = (1.f - s) * sqrt(max(1.f - p1 * p1, 0.f)) + s * p2;
  Float3 nh = p1 * t1 + p2 * t2 + sqrt(max(1.f - p1 * p1 - p2 * p2, 0.f)) * vh;
  return normalize(make_float3(_alpha_u * nh.x, _alpha_v * nh.y, max(nh.z, 0.f)));
}

Float3 MicrofacetDistribution::sample_visible_beckmann(Expr<float3> wi, Expr<float2> u_in) const {
  // Jakob 2014: stretch to alpha = 1 and rotate wi into the xz-plane; there
  // the visible slope x~ has the CDF (1 + erf(x~) + tan theta exp(-x~^2) /
  // sqrt(pi)) / 2 up to x~ = cot theta, found by Newton's method in the erf
  // domain t = erf(x~) (where it is nearly linear), and y~ is Gaussian.
  Float3 ws = normalize(make_float3(_alpha_u * wi.x, _alpha_v * wi.y, wi.z));
  Float sin_theta = sqrt(ws.x * ws.x + ws.y * ws.y);
  Float cos_theta = ws.z;
  Float cos_phi = ite(sin_theta > 0.f, ws.x / sin_theta, 1.f);
  Float sin_phi = ite(sin_theta > 0.f, ws.y / sin_theta, 0.f);
  Float tan_theta = sin_theta / cos_theta;
  Float cot_theta = cos_theta / sin_theta; // inf at normal incidence
  Float t_max = erf(cot_theta);
  // The slopes' tails beyond +-4.9 (probability 1e-11) are cut: erfinv(+-1).
  Float2 u = clamp(u_in, 1e-7f, 1.f - 1e-7f);
  Float tail = tan_theta * exp(-cot_theta * cot_theta) * inv_sqrt_pi; // 0 * 0 at normal
  Float target = u.x * (1.f + t_max + tail);
  // The first guess is the exact solution at theta = pi / 2.
  Float t = t_max - (1.f + t_max) * erf(sqrt(-log(u.x)));
  Float lo = -1.f, hi = t_max;
  for (int i = 0; i < 4; ++i) {
    Float slope = erfinv(t);
    Float value = 1.f + t + tan_theta * exp(-slope * slope) * inv_sqrt_pi - target;
    Float derivative = 1.f - slope * tan_theta;
    hi = ite(value > 0.f, t, hi);
    lo = ite(value > 0.f, lo, t);
    Float next = t - value / derivative;
    // Bisection where Newton leaves the bracket (the derivative vanishes at t_max).
    t = ite(next >= lo & next <= hi, next, 0.5f * (lo + hi));
  }
  Float x = erfinv(t);
  Float y = erfinv(2.f * u.y - 1.f);
  Float sx = (cos_phi * x - sin_phi * y) * _alpha_u;
  Float sy = (sin_phi * x + cos_phi * y) * _alpha_v;
  return normalize(make_float3(-sx, -sy, 1.f));
}

Float3 MicrofacetDistribution::sample_all(Expr<float2> u_in) const {
  // D(m) cos theta_m: the azimuth by its marginal (phi follows the stretched
  // circle (alpha_u cos psi, alpha_v sin psi)), then tan^2 theta by inverting
  // the CDF of the roughness along phi.
  Float2 u = make_float2(min(u_in.x, 1.f - 0x1p-24f), u_in.y);
  Float psi = (2.f * pi) * u.y;
  Float2 d = make_float2(_alpha_u * cos(psi), _alpha_v * sin(psi));
  d = d * rsqrt(dot(d, d));
  Float alpha2 = 1.f / (sqr(d.x / _alpha_u) + sqr(d.y / _alpha_v));
  Float tan2;
  if (_type == MicrofacetType::BECKMANN)
    tan2 = -alpha2 * log(1.f - u.x);
  else
    tan2 = alpha2 * u.x / (1.f - u.x);
  Float cos_theta = rsqrt(1.f + tan2);
  Float sin_theta = sqrt(tan2) * cos_theta;
  return make_float3(sin_theta * d.x, sin_theta * d.y, cos_theta);
}

Float read_roughness(const DeviceScene &scene, Expr<uint> texture, const SurfaceInteraction &it,
                     const SampledWavelengths &swl) {
  Float3 rgb = scene.evaluate_texture(texture, it, swl).xyz();
  // Mitsuba's eval_1 of a colour: its luminance (the value of a grey).
  return dot(rgb, make_float3(0.212671f, 0.715160f, 0.072169f));
}

} // namespace device

namespace host {

namespace {

constexpr double pi = std::numbers::pi;
constexpr double inv_sqrt_pi = 0.56418958354775628695;


double erfinv(double y) {
  if (y <= -1.0)
    return -INFINITY;
  if (y >= 1.0)
    return INFINITY;
  // Giles' approximation, polished by Newton's method on std::erf.
  double w = -std::log((1.0 - y) * (1.0 + y)), p = 0.0;
  for (int i = 0; i < 9; ++i)
    p = w < 5.0 ? giles_central[i] + p * (w - 2.5) : giles_tail[i] + p * (std::sqrt(w) - 3.0);
  double x = p * y;
  for (int i = 0; i < 3; ++i)
    x -= (std::erf(x) - y) / (2.0 * inv_sqrt_pi * std::exp(-x * x));
  return x;
}

} // namespace

MicrofacetDistribution::MicrofacetDistribution(MicrofacetType type, double alpha)
    : _type{type}, _alpha{std::max(alpha, double(min_microfacet_alpha))} {}

double MicrofacetDistribution::D(double3 m) const {
  if (!(m.z > 0.0))
    return 0.0;
  double cos2 = m.z * m.z, a2 = _alpha * _alpha;
  double r2 = (m.x * m.x + m.y * m.y) / a2;
  double result = _type == MicrofacetType::BECKMANN
                      ? std::exp(-r2 / cos2) / (pi * a2 * cos2 * cos2)
                      : 1.0 / (pi * a2 * (r2 + cos2) * (r2 + cos2));
  return result * m.z > 1e-20 ? result : 0.0;
}

double MicrofacetDistribution::smith_g1(double3 v, double3 m) const {
  if (!(luisa::dot(v, m) * v.z > 0.0))
    return 0.0;
  double xy2 = _alpha * _alpha * (v.x * v.x + v.y * v.y);
  if (xy2 == 0.0)
    return 1.0;
  if (_type == MicrofacetType::BECKMANN) {
    double a = std::abs(v.z) / std::sqrt(xy2);
    return 2.0 / (1.0 + std::erf(a) + std::exp(-a * a) * inv_sqrt_pi / a);
  }
  return 2.0 / (1.0 + std::sqrt(1.0 + xy2 / (v.z * v.z)));
}

double MicrofacetDistribution::beckmann_visible_slope(double cos_theta, double u) {
  double sin_theta = std::sqrt(std::max(1.0 - cos_theta * cos_theta, 0.0));
  double tan_theta = sin_theta / cos_theta, cot_theta = cos_theta / sin_theta;
  double t_max = std::erf(cot_theta);
  double tail = sin_theta > 0.0 ? tan_theta * std::exp(-cot_theta * cot_theta) * inv_sqrt_pi : 0.0;
  double target = u * (1.0 + t_max + tail);
  // Newton's method in the erf domain, bracketed (bisection where it leaves).
  double lo = -1.0, hi = t_max, t = 0.5 * (lo + hi);
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    double slope = erfinv(t);
    double value = 1.0 + t + tan_theta * std::exp(-slope * slope) * inv_sqrt_pi - target;
    if (std::abs(value) < 1e-15)
      break;
    (value > 0.0 ? hi : lo) = t;
    double next = t - value / (1.0 - slope * tan_theta);
    t = next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return erfinv(t);
}

double MicrofacetDistribution::pdf_visible(double3 wi, double3 m) const {
  if (!(wi.z > 0.0))
    return 0.0;
  return smith_g1(wi, m) * std::abs(luisa::dot(wi, m)) * D(m) / wi.z;
}

double3 MicrofacetDistribution::sample_visible(double3 wi, double2 u) const {
  double3 ws = luisa::normalize(double3{_alpha * wi.x, _alpha * wi.y, wi.z});
  double sin_theta = std::sqrt(ws.x * ws.x + ws.y * ws.y);
  double cos_phi = sin_theta > 0.0 ? ws.x / sin_theta : 1.0;
  double sin_phi = sin_theta > 0.0 ? ws.y / sin_theta : 0.0;
  double sx, sy;
  if (_type == MicrofacetType::GGX) {
    // Heitz 2018 in the plane of incidence (t1 = y, t2 = vh x t1).
    double r = std::sqrt(u.x), phi = 2.0 * pi * u.y;
    double p1 = r * std::cos(phi), p2 = r * std::sin(phi);
    double s = 0.5 * (1.0 + ws.z);
    p2 = (1.0 - s) * std::sqrt(std::max(1.0 - p1 * p1, 0.0)) + s * p2;
    double n = std::sqrt(std::max(1.0 - p1 * p1 - p2 * p2, 0.0));
    // In the plane of incidence t1 = (0, 1, 0) and t2 = vh x t1 = (-cos, 0, sin).
    double3 nh{-p2 * ws.z + n * sin_theta, p1, p2 * sin_theta + n * ws.z};
    double nz = std::max(nh.z, 1e-300);
    sx = -nh.x / nz;
    sy = -nh.y / nz;
  } else {
    sx = beckmann_visible_slope(ws.z, u.x);
    sy = erfinv(2.0 * u.y - 1.0);
  }
  // Rotate back to wi's azimuth, unstretch.
  double x = (cos_phi * sx - sin_phi * sy) * _alpha, y = (sin_phi * sx + cos_phi * sy) * _alpha;
  return luisa::normalize(double3{-x, -y, 1.0});
}

/// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n, Golub-Welsch
/// initial guesses).
void gauss_legendre(int n, std::vector<double> &x, std::vector<double> &w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(pi * (i + 0.75) / (n + 0.5)), dp = 0.0;
    for (int k = 0; k < 100; ++k) {
      double p0 = 1.0, p1 = z;
      for (int j = 2; j <= n; ++j) {
        double p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16)
        break;
    }
    x[i] = 0.5 * (1.0 - z);
    w[i] = 1.0 / ((1.0 - z * z) * dp * dp);
  }
}

namespace {

template <typename F>
double integrate_visible(const MicrofacetDistribution &distribution, double cos_theta_i, int order,
                         F &&integrand) {
  std::vector<double> x, w;
  gauss_legendre(order, x, w);
  double ci = std::clamp(cos_theta_i, 0.0, 1.0);
  double3 wi{std::sqrt(1.0 - ci * ci), 0.0, ci};
  double sum = 0.0;
  if (distribution.type() == MicrofacetType::BECKMANN) {
    // Jakob's mapping is separable in the plane of incidence: one Newton
    // solve per node of u.x, one erfinv per node of u.y.
    double a = distribution.alpha();
    double3 ws = luisa::normalize(double3{a * wi.x, 0.0, wi.z});
    std::vector<double> sx(order), sy(order);
    for (int i = 0; i < order; ++i) {
      sx[i] = MicrofacetDistribution::beckmann_visible_slope(ws.z, x[i]);
      sy[i] = erfinv(2.0 * x[i] - 1.0);
    }
    for (int i = 0; i < order; ++i)
      for (int j = 0; j < order; ++j)
        sum += w[i] * w[j] * integrand(wi, luisa::normalize(double3{-a * sx[i], -a * sy[j], 1.0}));
    return sum;
  }
  for (int i = 0; i < order; ++i)
    for (int j = 0; j < order; ++j)
      sum += w[i] * w[j] * integrand(wi, distribution.sample_visible(wi, {x[i], x[j]}));
  return sum;
}

} // namespace

double microfacet_reflectance(const MicrofacetDistribution &distribution, double cos_theta_i,
                              double eta, int order) {
  return integrate_visible(distribution, cos_theta_i, order, [&](double3 wi, double3 m) {
    double c = luisa::dot(wi, m);
    double3 wo = m * (2.0 * c) - wi;
    if (!(wo.z > 0.0))
      return 0.0;
    double f = eta == 0.0 ? 1.0 : fresnel_dielectric_reflectance(c, eta);
    return f * distribution.smith_g1(wo, m);
  });
}

double microfacet_transmittance(const MicrofacetDistribution &distribution, double cos_theta_i,
                                double eta, int order) {
  return integrate_visible(distribution, cos_theta_i, order, [&](double3 wi, double3 m) {
    double c = luisa::dot(wi, m);
    double eta_ti = c >= 0.0 ? 1.0 / eta : eta; // Snell's ratio along the direction of travel
    double cos_t2 = 1.0 - eta_ti * eta_ti * (1.0 - c * c);
    if (!(cos_t2 > 0.0))
      return 0.0; // total internal reflection
    double cos_t = std::copysign(std::sqrt(cos_t2), -c);
    double3 wo = m * (c * eta_ti + cos_t) - wi * eta_ti;
    if (!(wo.z < 0.0))
      return 0.0;
    return (1.0 - fresnel_dielectric_reflectance(c, eta)) * distribution.smith_g1(wo, m);
  });
}

} // namespace host
} // namespace luisa::render
