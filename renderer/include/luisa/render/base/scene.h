//===- scene.h - the host scene graph ---------------------------*- C++ -*-===//
//
//   std::unique_ptr<Scene> scene = Scene::load("cbox.xml", {{"spp", "64"}});
//
// A Scene is what a scene file says, as plugin instances: the sensor (with
// its film, filter and sampler), the integrator, the shapes flattened into
// accel instances, the lights, and every material and texture they use.
// SceneLoader creates the plugins: one instance per description, so that
// references share it, and every parameter a plugin does not read is an
// error naming its file and line.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/camera.h"
#include "luisa/render/base/integrator.h"
#include "luisa/render/base/light.h"
#include "luisa/render/base/material.h"
#include "luisa/render/base/shape.h"
#include "luisa/render/base/spectrum.h"
#include "luisa/render/base/texture.h"
#include "luisa/render/loaders/mitsuba_xml.h"

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <typeinfo>
#include <vector>

namespace luisa::render {

class SceneLoader {
public:
  SceneLoader() = default;
  SceneLoader(const SceneLoader &) = delete;
  SceneLoader &operator=(const SceneLoader &) = delete;

  /// The plugin `desc` describes, created on first use; a SceneError when
  /// it is not a T (e.g. a texture where a BSDF belongs).
  template <typename T>
  [[nodiscard]] T *load(const NodeDesc &desc) {
    SceneNode *node = load_node(desc);
    T *typed = dynamic_cast<T *>(node);
    if (!typed)
      throw SceneError{desc.location, desc.describe() + " cannot be used here"};
    return typed;
  }
  [[nodiscard]] SceneNode *load_node(const NodeDesc &desc);

  /// A texture parameter: a nested texture, or an <rgb>, <spectrum>,
  /// <float> or <integer> (converted for `usage`); `fallback` where the
  /// property is absent (an error if there is none).
  [[nodiscard]] const Texture *load_texture(const Properties &props, std::string_view name,
                                            std::optional<float3> fallback,
                                            SpectrumUsage usage = SpectrumUsage::ALBEDO);
  /// A colour parameter that must be constant (no texture), as linear sRGB.
  [[nodiscard]] float3 load_color(const Properties &props, std::string_view name,
                                  float3 fallback, SpectrumUsage usage = SpectrumUsage::ALBEDO);
  /// Emitters that live on a shape ("area", "directionalarea").
  [[nodiscard]] static bool is_shape_emitter(std::string_view plugin) noexcept {
    return plugin == "area" || plugin == "directionalarea";
  }
  /// An `area` emitter nested in or referenced by `shape`: each shape gets
  /// its own, even where several reference one description.
  [[nodiscard]] Light *load_area_light(const NodeDesc &desc, const Shape *shape);
  /// The shape an area light being constructed belongs to.
  [[nodiscard]] const Shape *area_light_shape() const noexcept { return _area_light_shape; }
  /// The area emitter descriptions some shape took.
  [[nodiscard]] const std::set<const NodeDesc *> &attached_area_lights() const noexcept {
    return _attached_area_lights;
  }

  [[nodiscard]] const std::vector<std::unique_ptr<SceneNode>> &nodes() const noexcept {
    return _nodes;
  }
  /// Bytes of mesh data loaded so far.
  size_t mesh_bytes = 0;

private:
  SceneNode *create(const NodeDesc &desc);

  std::map<const NodeDesc *, SceneNode *> _loaded;
  std::map<const Property *, const Texture *> _constants;
  std::vector<const NodeDesc *> _loading;
  std::vector<std::unique_ptr<SceneNode>> _nodes;
  const Shape *_area_light_shape = nullptr;
  std::set<const NodeDesc *> _attached_area_lights;
};

struct SceneStatistics {
  double parse_seconds = 0.0;
  double load_seconds = 0.0; // plugins, meshes and textures
  size_t files = 0;
  size_t triangles = 0;
  size_t vertices = 0;
  size_t mesh_bytes = 0;
};

class Scene {
public:
  [[nodiscard]] static std::unique_ptr<Scene> load(const std::filesystem::path &file,
                                                   std::span<const SceneParameter> parameters = {});
  /// From memory (tests, the fuzzer); relative names resolve in `directory`.
  [[nodiscard]] static std::unique_ptr<Scene>
  load_string(std::string_view text, std::string_view name, const std::filesystem::path &directory,
              std::span<const SceneParameter> parameters = {});

  [[nodiscard]] const std::string &name() const noexcept { return _name; }
  [[nodiscard]] Camera *camera() const noexcept { return _camera; }
  [[nodiscard]] Integrator *integrator() const noexcept { return _integrator; }
  [[nodiscard]] const std::vector<ShapeInstance> &instances() const noexcept { return _instances; }
  /// Area lights in instance order, then the others in file order.
  [[nodiscard]] const std::vector<const Light *> &lights() const noexcept { return _lights; }
  [[nodiscard]] const SceneStatistics &statistics() const noexcept { return _statistics; }
  [[nodiscard]] const SceneDescription &description() const noexcept { return _description; }

private:
  Scene(SceneDescription description, std::string name);
  void instantiate();

  SceneDescription _description;
  std::string _name;
  SceneLoader _loader;
  Camera *_camera = nullptr;
  Integrator *_integrator = nullptr;
  std::vector<ShapeInstance> _instances;
  std::vector<const Light *> _lights;
  SceneStatistics _statistics;
};

} // namespace luisa::render
