//===- plugins.cpp - what every plugin of a kind shares --------------------===//
//
// The constructors of the plugin base classes read the parameters Mitsuba
// reads in its base classes (Sensor, Film, Sampler, Shape), so that each
// plugin file reads only its own.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/camera.h"
#include "luisa/render/base/device_scene.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/scene.h"
#include "luisa/render/base/shape.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

namespace luisa::render {

namespace {

/// A description with no properties: the plugin a scene gets where it
/// names none (Mitsuba's defaults).
const NodeDesc &default_node(NodeKind kind, const char *plugin) {
  static std::map<std::pair<NodeKind, std::string>, std::unique_ptr<NodeDesc>> defaults;
  static std::mutex mutex;
  std::lock_guard lock{mutex};
  auto &slot = defaults[{kind, plugin}];
  if (!slot) {
    slot = std::make_unique<NodeDesc>();
    slot->kind = kind;
    slot->plugin = plugin;
  }
  return *slot;
}

/// The single nested plugin of `kind`, or null; two are an error.
const NodeDesc *single_node(const Properties &props, NodeKind kind) {
  std::vector<const NodeDesc *> nodes = props.nodes(kind);
  if (nodes.size() > 1)
    throw SceneError{nodes[1]->location, props.desc().describe() + " has more than one <" +
                                             std::string(tag_name(kind)) + ">"};
  return nodes.empty() ? nullptr : nodes.front();
}

} // namespace

bool Filter::is_pixel_box() const noexcept { return plugin() == "box" && radius() == 0.5f; }

Film::Film(SceneLoader &loader, const Properties &props) : SceneNode{props} {
  int64_t width = props.get_int("width", 768), height = props.get_int("height", 576);
  if (width <= 0 || height <= 0 || width > 65536 || height > 65536)
    props.error(props.has("width") ? "width" : "height",
                "the film size must be 1 to 65536 pixels, not " + std::to_string(width) + "x" +
                    std::to_string(height));
  _size = uint2{static_cast<uint>(width), static_cast<uint>(height)};
  int64_t ox = props.get_int("crop_offset_x", 0), oy = props.get_int("crop_offset_y", 0);
  int64_t cw = props.get_int("crop_width", width - ox), ch = props.get_int("crop_height", height - oy);
  if (ox < 0 || oy < 0 || cw <= 0 || ch <= 0 || ox + cw > width || oy + ch > height)
    props.error("the crop window (offset " + std::to_string(ox) + ", " + std::to_string(oy) +
                ", size " + std::to_string(cw) + "x" + std::to_string(ch) +
                ") is not inside the film");
  _crop_offset = uint2{static_cast<uint>(ox), static_cast<uint>(oy)};
  _crop_size = uint2{static_cast<uint>(cw), static_cast<uint>(ch)};
  static constexpr std::string_view pixel_formats[] = {"rgb", "rgba"};
  _alpha = props.get_choice("pixel_format", "rgb", pixel_formats) == "rgba";
  // Images are written in float32 whatever the component format says;
  // float16 and float32 are accepted as Mitsuba's two float formats.
  static constexpr std::string_view component_formats[] = {"float16", "float32"};
  (void)props.get_choice("component_format", "float16", component_formats);
  static constexpr std::string_view file_formats[] = {"openexr", "exr"};
  (void)props.get_choice("file_format", "openexr", file_formats);
  if (props.get_bool("sample_border", false))
    props.error("sample_border", "sample_border = true is not implemented");
  (void)props.get_bool("compensate", false);
  const NodeDesc *filter = single_node(props, NodeKind::FILTER);
  _filter = loader.load<Filter>(filter ? *filter : default_node(NodeKind::FILTER, "gaussian"));
}

void Film::set_size(uint2 size) {
  double sx = double(size.x) / _size.x, sy = double(size.y) / _size.y;
  _crop_offset = uint2{static_cast<uint>(std::floor(_crop_offset.x * sx)),
                       static_cast<uint>(std::floor(_crop_offset.y * sy))};
  _crop_size = uint2{std::max(1u, static_cast<uint>(std::lround(_crop_size.x * sx))),
                     std::max(1u, static_cast<uint>(std::lround(_crop_size.y * sy)))};
  _crop_size.x = std::min(_crop_size.x, size.x - _crop_offset.x);
  _crop_size.y = std::min(_crop_size.y, size.y - _crop_offset.y);
  _size = size;
}

Sampler::Sampler(SceneLoader &, const Properties &props) : SceneNode{props} {
  int64_t count = props.get_int("sample_count", 4);
  if (count <= 0 || count > (int64_t(1) << 24))
    props.error("sample_count", "sample_count must be 1 to 2^24, not " + std::to_string(count));
  _sample_count = static_cast<uint32_t>(count);
  int64_t seed = props.get_int("seed", 0);
  if (seed < 0 || seed > 0xffffffffll)
    props.error("seed", "seed must be 0 to 2^32 - 1");
  _seed = static_cast<uint32_t>(seed);
}

Camera::Camera(SceneLoader &loader, const Properties &props) : SceneNode{props} {
  _to_world = props.get_transform("to_world", Transform{});
  if (!_to_world.is_affine() || !(std::abs(_to_world.determinant3x3()) > 0.0))
    props.error("to_world", "the sensor's to_world is singular or not affine");
  _near_clip = static_cast<float>(props.get_float("near_clip", 1e-2));
  _far_clip = static_cast<float>(props.get_float("far_clip", 1e4));
  if (!(_near_clip > 0.f) || !(_far_clip > _near_clip))
    props.error("need 0 < near_clip < far_clip (near " + std::to_string(_near_clip) + ", far " +
                std::to_string(_far_clip) + ")");
  double open = props.get_float("shutter_open", 0.0), close = props.get_float("shutter_close", 0.0);
  if (close != open)
    props.error("shutter_close", "motion blur (shutter_close > shutter_open) is not implemented");
  const NodeDesc *film = single_node(props, NodeKind::FILM);
  _film = loader.load<Film>(film ? *film : default_node(NodeKind::FILM, "hdrfilm"));
  const NodeDesc *sampler = single_node(props, NodeKind::SAMPLER);
  _sampler = loader.load<Sampler>(sampler ? *sampler : default_node(NodeKind::SAMPLER, "independent"));
}

std::string_view geometry_name(GeometryKind kind) noexcept {
  switch (kind) {
  case GeometryKind::MESH: return "triangle mesh";
  case GeometryKind::SPHERE: return "sphere";
  case GeometryKind::DISK: return "disk";
  case GeometryKind::CYLINDER: return "cylinder";
  }
  return "?";
}

Shape::Shape(SceneLoader &loader, const Properties &props) : SceneNode{props} {
  _flip_normals = props.get_bool("flip_normals", false);
  for (const char *medium : {"interior", "exterior"})
    if (props.has(medium))
      props.error(medium, "participating media are not implemented yet");
  const NodeDesc *bsdf = single_node(props, NodeKind::BSDF);
  _material = loader.load<Material>(bsdf ? *bsdf : default_node(NodeKind::BSDF, "diffuse"));
  if (const NodeDesc *emitter = single_node(props, NodeKind::EMITTER)) {
    if (!SceneLoader::is_shape_emitter(emitter->plugin))
      throw SceneError{emitter->location, "a <shape> holds only 'area' and 'directionalarea' emitters, not '" +
                                              emitter->plugin + "'"};
    _emitter = loader.load_area_light(*emitter, this);
  }
}

ShapeInstance Shape::make_instance(GeometryKind kind, std::shared_ptr<const MeshData> mesh,
                                   const Transform &to_world) const {
  ShapeInstance instance;
  instance.kind = kind;
  instance.mesh = std::move(mesh);
  instance.to_world = to_world;
  instance.flip_normals = _flip_normals;
  instance.material = _material;
  instance.emitter = _emitter;
  instance.shape = this;
  return instance;
}

compute::Float3 Light::evaluate(device::ParameterReader &, const device::SurfaceInteraction &,
                                const device::SampledWavelengths &,
                                const device::DeviceScene &) const {
  return compute::make_float3(0.f);
}

compute::Float Light::pdf(device::ParameterReader &, const device::SurfaceInteraction &,
                          compute::Expr<float3>, const device::DeviceScene &) const {
  return compute::Float{0.f};
}

std::string describe_bsdf_flags(uint32_t flags) {
  static constexpr std::pair<uint32_t, const char *> names[] = {
      {bsdf_flags::DIFFUSE_REFLECTION, "diffuse reflection"},
      {bsdf_flags::DIFFUSE_TRANSMISSION, "diffuse transmission"},
      {bsdf_flags::GLOSSY_REFLECTION, "glossy reflection"},
      {bsdf_flags::GLOSSY_TRANSMISSION, "glossy transmission"},
      {bsdf_flags::DELTA_REFLECTION, "delta reflection"},
      {bsdf_flags::DELTA_TRANSMISSION, "delta transmission"},
      {bsdf_flags::NULL_TRANSMISSION, "null transmission"}};
  std::string s;
  for (auto [bit, name] : names)
    if (flags & bit)
      s += (s.empty() ? "" : ", ") + std::string(name);
  return s.empty() ? "no lobes" : s;
}

} // namespace luisa::render
