//===- envmap.cpp - an environment map ---------------------------------------===//
//
// Mitsuba's `envmap`:
//
// | parameter | default | |
// |---|---|---|
// | filename | - | a latitude-longitude image of radiance: OpenEXR (.exr) or Radiance RGBE (.hdr); RGB, or Y as grey (alpha is ignored) |
// | scale | 1 | a factor on the image's radiance; not negative |
// | to_world | identity | the emitter-to-world rotation (a reflection or a uniform scale is accepted, and the scale ignored; shear is an error) |
//
// Mitsuba's conventions, so that renders compare: in the emitter's frame a
// direction d has u = atan2(d.x, -d.z) / 2 pi and v = acos(d.y) / pi: the
// image's top row is +y, its left and right edges meet at -z, and u grows
// through +x (u = 1/4) and +z (the centre column) to -x. The radiance is the image interpolated bilinearly with phi
// texel-centred (texel i at u = (i + 1/2) / W, wrapping around from the last
// column to the first) and theta corner-aligned (row j at v = j / (H - 1),
// clamped): what Mitsuba's lookup with its halo columns computes; here the
// wrap is index arithmetic on four texel reads, exact on every backend.
// Images smaller than 2 x 3 are padded by repeating the last column and row,
// as Mitsuba's pad_to. `to_world` rotates directions (Mitsuba applies its
// linear part to them; translation has no effect).
//
// Sampling. The radiance is bilinear on patches between four neighbouring
// texel centres: patch (c, j) spans u in [(c + 1/2) / W, (c + 3/2) / W)
// (half a texel from the texel grid, as Mitsuba's warp grid is) and v in
// [j / (H - 1), (j + 1) / (H - 1)]. A patch is chosen with probability in
// proportion to its solid angle times the mean luminance of its corners
// (zero exactly where the radiance is zero), then a direction uniformly in
// solid angle within it (u uniform, cos theta uniform): the pdf is the
// patch's probability over its solid angle, finite at the poles. (Mitsuba's
// Hierarchical2D warp is piecewise bilinear in (u, v) instead, with a pdf
// of p(u, v) / (2 pi^2 sin theta); the integrand is the same, only the
// variance and the MIS weights differ, which leaves the expectation of the
// image unchanged.)
//
// The 2-D distribution is a marginal alias table over the H - 1 patch rows
// and a conditional alias table per row (Walker; AliasTable): sampling is
// two table lookups whatever the resolution, and the pdf one word, where
// hierarchical sampling (Mitsuba's mip-map warp) descends log2(resolution)
// levels per sample. Alias tables give up the monotonicity of the warp,
// hence the stratification of the sampler's points across patches; for
// next-event estimation with one sample per vertex that costs little, and
// splitting the choice into row and column keeps more bits of each uniform
// for the position inside the patch than one table over all patches would.
// Its power (light selection by power) is 4 pi * pi r^2 times the mean
// luminance over directions, r the scene's bounding sphere's radius (pbrt's
// ImageInfiniteLight::Phi, the mean weight of Mitsuba's sample_ray).
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/light_sampler.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/image_io.h"

#include <luisa/core/math.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>

namespace luisa::render {

using namespace luisa::compute;

namespace {

constexpr float pi = std::numbers::pi_v<float>;

/// Mitsuba's direction_to_uv in the emitter's frame.
Float2 direction_to_uv(Expr<float3> d) {
  return make_float2(atan2(d.x, -d.z) * (0.5f / pi), acos(clamp(d.y, -1.f, 1.f)) * (1.f / pi));
}

} // namespace

class EnvironmentMap final : public Light {
public:
  EnvironmentMap(SceneLoader &, const Properties &props) : Light{props} {
    std::filesystem::path file = props.get_file("filename");
    std::string extension = file.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (extension != ".exr" && extension != ".hdr")
      props.error("filename", "an 'envmap' reads a latitude-longitude image of radiance in "
                              "OpenEXR (.exr) or Radiance RGBE (.hdr) format, not '" +
                                  file.filename().string() + "'");
    double scale = props.get_float("scale", 1.0);
    if (!(scale >= 0.0) || !std::isfinite(scale))
      props.error("scale", "an 'envmap' scale must be finite and not negative");
    _scale = static_cast<float>(scale);
    read_rotation(props);
    ImageData image;
    try {
      image = load_image(file);
    } catch (const std::exception &e) {
      props.error("filename", e.what());
    }
    if (image.srgb)
      props.error("filename", "'" + file.filename().string() +
                                  "' holds 8- or 16-bit values, not radiance");
    if (image.size.x == 0 || image.size.y == 0 || image.channel_count() == 0)
      props.error("filename", "'" + file.filename().string() + "' is empty");
    to_texels(image);
    build_distribution();
  }

  [[nodiscard]] bool is_delta() const noexcept override { return false; }
  [[nodiscard]] bool is_environment() const noexcept override { return true; }
  [[nodiscard]] double power() const override {
    // _weight_sum is the luminance integrated over the sphere.
    double r = _bounds.radius;
    return std::numbers::pi * r * r * double(_scale) * _weight_sum;
  }
  void encode(ParameterEncoder &encoder) const override {
    _bounds = encoder.context().scene_bounds();
    encoder.write(encoder.context().image_slot(_texels, false, 0u, false));
    encoder.write(encoder.context().buffer_slot(_distribution));
    encoder.write(_texels.size.x);
    encoder.write(_texels.size.y);
    encoder.write(_scale);
    for (const double3 *rows : {_to_world, _to_local})
      for (int r = 0; r < 3; ++r)
        encoder.write(float3{static_cast<float>(rows[r].x), static_cast<float>(rows[r].y),
                             static_cast<float>(rows[r].z)});
  }

  device::LightSample sample(device::ParameterReader &parameters, const device::SurfaceInteraction &,
                             Expr<float2> u, const device::SampledWavelengths &,
                             const device::DeviceScene &scene) const override {
    Parameters p = read(parameters);
    UInt rows = p.height - 1u, columns = p.width;
    // The row from the marginal table, then the column from its row's.
    Float v_in_patch, u_in_patch;
    UInt row = pick(scene, p.distribution, 0u, rows, u.x, v_in_patch);
    UInt row_base = 2u * rows + 3u * row * columns;
    UInt column = pick3(scene, p.distribution, row_base, columns, u.y, u_in_patch);
    Float pdf = as<float>(scene.read_word(p.distribution, row_base + 3u * column + 2u));
    // Uniform in solid angle inside the patch.
    Float rows_f = cast<float>(rows);
    Float cos0 = cos(cast<float>(row) * (pi / rows_f));
    Float cos1 = cos(cast<float>(row + 1u) * (pi / rows_f));
    Float cos_theta = clamp(cos0 + (cos1 - cos0) * v_in_patch, -1.f, 1.f);
    Float sin_theta = sqrt(max((1.f - cos_theta) * (1.f + cos_theta), 0.f));
    Float u_texture = (cast<float>(column) + 0.5f + u_in_patch) / cast<float>(columns);
    Float phi = 2.f * pi * u_texture;
    Float3 local = make_float3(sin(phi) * sin_theta, cos_theta, -cos(phi) * sin_theta);
    device::LightSample s;
    s.wo = to_world(p, local);
    s.pdf = pdf;
    s.distance = Float{std::numeric_limits<float>::infinity()};
    s.L = lookup(scene, p, make_float2(u_texture, acos(cos_theta) * (1.f / pi)));
    return s;
  }

  Float3 evaluate_direction(device::ParameterReader &parameters, Expr<float3> direction,
                            const device::SampledWavelengths &,
                            const device::DeviceScene &scene) const override {
    Parameters p = read(parameters);
    return lookup(scene, p, direction_to_uv(to_local(p, direction)));
  }

  Float pdf_direction(device::ParameterReader &parameters, Expr<float3> direction,
                      const device::DeviceScene &scene) const override {
    Parameters p = read(parameters);
    UInt rows = p.height - 1u, columns = p.width;
    Float2 uv = direction_to_uv(to_local(p, direction));
    Float u = uv.x - floor(uv.x);
    // Patch c starts at texel c's centre; + W keeps the value positive.
    Float x = u * cast<float>(columns) + (cast<float>(columns) - 0.5f);
    UInt column = cast<uint>(floor(x)) % columns;
    UInt row = min(cast<uint>(clamp(uv.y, 0.f, 1.f) * cast<float>(rows)), rows - 1u);
    return as<float>(
        scene.read_word(p.distribution, 2u * rows + 3u * (row * columns + column) + 2u));
  }

private:
  struct Parameters {
    UInt image, distribution, width, height;
    Float scale;
    Float3 world[3], local[3]; // the rows of to_world's rotation and of its inverse
  };

  [[nodiscard]] static Parameters read(device::ParameterReader &reader) {
    Parameters p;
    p.image = reader.read_uint();
    p.distribution = reader.read_uint();
    p.width = reader.read_uint();
    p.height = reader.read_uint();
    p.scale = reader.read_float();
    for (Float3 &row : p.world)
      row = reader.read_float3();
    for (Float3 &row : p.local)
      row = reader.read_float3();
    return p;
  }
  [[nodiscard]] static Float3 to_world(const Parameters &p, Expr<float3> d) {
    return normalize(make_float3(dot(p.world[0], d), dot(p.world[1], d), dot(p.world[2], d)));
  }
  [[nodiscard]] static Float3 to_local(const Parameters &p, Expr<float3> d) {
    return make_float3(dot(p.local[0], d), dot(p.local[1], d), dot(p.local[2], d));
  }

  /// The bilinear lookup: u wraps (texel-centred), v clamps (corner-aligned).
  [[nodiscard]] static Float3 lookup(const device::DeviceScene &scene, const Parameters &p,
                                     Expr<float2> uv) {
    Float width = cast<float>(p.width), height = cast<float>(p.height);
    Float u = uv.x - floor(uv.x), v = clamp(uv.y, 0.f, 1.f);
    // x + W - 1/2 >= 0, so that texel -1 wraps to W - 1 by the modulo.
    Float x = u * width + (width - 0.5f), y = v * (height - 1.f);
    Float x0 = floor(x), y0 = min(floor(y), height - 2.f);
    Float fx = x - x0, fy = y - y0;
    UInt i0 = cast<uint>(x0) % p.width, i1 = (i0 + 1u) % p.width;
    UInt j0 = min(cast<uint>(y0), p.height - 2u), j1 = j0 + 1u;
    Float3 t00 = scene.read_image(p.image, make_uint2(i0, j0)).xyz();
    Float3 t10 = scene.read_image(p.image, make_uint2(i1, j0)).xyz();
    Float3 t01 = scene.read_image(p.image, make_uint2(i0, j1)).xyz();
    Float3 t11 = scene.read_image(p.image, make_uint2(i1, j1)).xyz();
    Float3 top = t00 + (t10 - t00) * fx, bottom = t01 + (t11 - t01) * fx;
    return (top + (bottom - top) * fy) * p.scale;
  }

  /// Alias-table sampling of `n` entries of (threshold, alias) word pairs
  /// at `base`: the entry, and `remainder` a fresh uniform number from what
  /// is left of `u`.
  [[nodiscard]] static UInt pick(const device::DeviceScene &scene, Expr<uint> slot,
                                 Expr<uint> base, Expr<uint> n, Expr<float> u, Float &remainder) {
    return pick_strided(scene, slot, base, 2u, n, u, remainder);
  }
  /// The same over (threshold, alias, pdf) word triples.
  [[nodiscard]] static UInt pick3(const device::DeviceScene &scene, Expr<uint> slot,
                                  Expr<uint> base, Expr<uint> n, Expr<float> u, Float &remainder) {
    return pick_strided(scene, slot, base, 3u, n, u, remainder);
  }
  [[nodiscard]] static UInt pick_strided(const device::DeviceScene &scene, Expr<uint> slot,
                                         Expr<uint> base, uint32_t stride, Expr<uint> n,
                                         Expr<float> u, Float &remainder) {
    Float scaled = u * cast<float>(n);
    UInt i = min(cast<uint>(scaled), n - 1u);
    Float r = clamp(scaled - cast<float>(i), 0.f, 1.f);
    Float threshold = as<float>(scene.read_word(slot, base + stride * i));
    UInt alias = scene.read_word(slot, base + stride * i + 1u);
    Bool keep = r < threshold;
    // keep: 0 <= r < threshold; else threshold <= r < 1: neither divides by 0.
    remainder = ite(keep, r / threshold, (r - threshold) / (1.f - threshold));
    remainder = clamp(remainder, 0.f, 0x1.fffffep-1f);
    return ite(keep, i, alias);
  }

  void read_rotation(const Properties &props) {
    Transform t = props.get_transform("to_world", Transform{});
    double3 columns[3];
    for (int c = 0; c < 3; ++c)
      columns[c] = double3{t(0, c), t(1, c), t(2, c)};
    double s = std::cbrt(std::abs(t.determinant3x3()));
    bool orthogonal = s > 0.0 && std::isfinite(s) && t.is_affine();
    for (int a = 0; a < 3 && orthogonal; ++a)
      for (int b = 0; b < 3; ++b)
        orthogonal &= std::abs(dot(columns[a], columns[b]) / (s * s) - (a == b ? 1.0 : 0.0)) < 1e-4;
    if (!orthogonal)
      props.error("to_world", "an 'envmap' to_world must be a rotation (directions are "
                              "rotated; shear and non-uniform scale are errors)");
    // The inverse (not the transpose: a rotation given to six digits is
    // orthogonal only to about 1e-6), so that to_local(to_world(d)) = d.
    Transform inverse = t.inverse();
    for (int r = 0; r < 3; ++r) {
      _to_world[r] = double3{t(r, 0) / s, t(r, 1) / s, t(r, 2) / s};
      _to_local[r] = double3{inverse(r, 0) * s, inverse(r, 1) * s, inverse(r, 2) * s};
    }
  }

  /// To linear RGB texels (A = 1), padded to at least 2 x 3.
  void to_texels(const ImageData &image) {
    uint32_t w = image.size.x, h = image.size.y;
    size_t c = image.channel_count();
    int r = image.channel("R"), g = image.channel("G"), b = image.channel("B"),
        y = image.channel("Y");
    if (r < 0 && y < 0)
      r = 0, g = c > 1 ? 1 : 0, b = c > 2 ? 2 : 0;
    int channels[3] = {r >= 0 ? r : y, r >= 0 && g >= 0 ? g : (r >= 0 ? r : y),
                       r >= 0 && b >= 0 ? b : (r >= 0 ? r : y)};
    uint32_t width = std::max(w, 2u), height = std::max(h, 3u);
    _texels.size = uint2{width, height};
    _texels.channels = {"R", "G", "B", "A"};
    _texels.pixels.resize(size_t(width) * height * 4);
    for (uint32_t j = 0; j < height; ++j)
      for (uint32_t i = 0; i < width; ++i) {
        const float *p = &image.pixels[(size_t(std::min(j, h - 1)) * w + std::min(i, w - 1)) * c];
        float *q = &_texels.pixels[(size_t(j) * width + i) * 4];
        for (int k = 0; k < 3; ++k)
          q[k] = p[channels[k]];
        q[3] = 1.f;
      }
  }

  /// The marginal and conditional alias tables (see the file's header):
  /// words [0, 2 (H - 1)) are the rows' (threshold, alias), then per patch
  /// (threshold, alias, pdf in solid angle), row by row.
  void build_distribution() {
    uint32_t width = _texels.size.x, height = _texels.size.y;
    uint32_t rows = height - 1, columns = width;
    std::vector<double> luminances(size_t(width) * height);
    for (size_t k = 0; k < luminances.size(); ++k) {
      const float *q = &_texels.pixels[k * 4];
      double l = luminance(double3{q[0], q[1], q[2]});
      luminances[k] = std::isfinite(l) ? std::max(l, 0.0) : 0.0;
    }
    auto lum = [&](uint32_t i, uint32_t j) { return luminances[size_t(j) * width + i]; };
    std::vector<double> weights(size_t(rows) * columns), solid_angles(rows);
    double dphi = 2.0 * std::numbers::pi / columns;
    _weight_sum = 0.0;
    for (uint32_t j = 0; j < rows; ++j) {
      solid_angles[j] = dphi * (std::cos(j * std::numbers::pi / rows) -
                                std::cos((j + 1) * std::numbers::pi / rows));
      for (uint32_t c = 0; c < columns; ++c) {
        uint32_t c1 = (c + 1) % width;
        double mean = 0.25 * (lum(c, j) + lum(c1, j) + lum(c, j + 1) + lum(c1, j + 1));
        weights[size_t(j) * columns + c] = mean * solid_angles[j];
        _weight_sum += mean * solid_angles[j];
      }
    }
    // A black image: sample the sphere uniformly (its radiance is zero).
    bool black = !(_weight_sum > 0.0) || !std::isfinite(_weight_sum);
    if (black) {
      _weight_sum = 0.0;
      for (uint32_t j = 0; j < rows; ++j)
        std::fill_n(weights.begin() + size_t(j) * columns, columns, solid_angles[j]);
    }
    double total = 0.0;
    std::vector<double> row_weights(rows, 0.0);
    for (uint32_t j = 0; j < rows; ++j) {
      for (uint32_t c = 0; c < columns; ++c)
        row_weights[j] += weights[size_t(j) * columns + c];
      total += row_weights[j];
    }
    _distribution.clear();
    _distribution.reserve(2 * size_t(rows) + 3 * weights.size());
    AliasTable marginal = AliasTable::build(row_weights);
    for (uint32_t j = 0; j < rows; ++j) {
      _distribution.push_back(std::bit_cast<uint32_t>(marginal.threshold[j]));
      _distribution.push_back(marginal.alias[j]);
    }
    for (uint32_t j = 0; j < rows; ++j) {
      std::span<const double> row{weights.data() + size_t(j) * columns, columns};
      // A row of zero weight is never chosen; its table is uniform.
      AliasTable conditional =
          row_weights[j] > 0.0 ? AliasTable::build(row)
                               : AliasTable::build(std::vector<double>(columns, 1.0));
      for (uint32_t c = 0; c < columns; ++c) {
        double pdf = row[c] / total / solid_angles[j];
        _distribution.push_back(std::bit_cast<uint32_t>(conditional.threshold[c]));
        _distribution.push_back(conditional.alias[c]);
        _distribution.push_back(std::bit_cast<uint32_t>(static_cast<float>(pdf)));
      }
    }
  }

  ImageData _texels;
  float _scale = 1.f;
  double3 _to_world[3], _to_local[3]; // rows of the rotation and of its inverse
  std::vector<uint32_t> _distribution;
  double _weight_sum = 0.0; // luminance integrated over the sphere, before scale
  /// Learnt when encoded (Mitsuba's set_scene), for power().
  mutable BoundingSphere _bounds;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(EMITTER, "envmap", luisa::render::EnvironmentMap)
