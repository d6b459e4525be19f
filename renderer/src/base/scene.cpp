//===- scene.cpp - the host scene graph ------------------------------------===//

#include "luisa/render/base/scene.h"

#include <algorithm>
#include <chrono>

namespace luisa::render {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string list(const std::vector<std::string> &names) {
  if (names.empty())
    return "none is implemented yet";
  std::string s;
  for (const std::string &n : names)
    s += (s.empty() ? "'" : ", '") + n + "'";
  return "valid: " + s;
}

float3 to_float3(double3 v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

} // namespace

// --- SceneLoader ------------------------------------------------------------

SceneNode *SceneLoader::load_node(const NodeDesc &desc) {
  if (auto it = _loaded.find(&desc); it != _loaded.end())
    return it->second;
  if (desc.kind == NodeKind::EMITTER && is_shape_emitter(desc.plugin))
    throw SceneError{desc.location, "an '" + desc.plugin + "' emitter must be nested in or referenced by "
                                    "a <shape>"};
  SceneNode *node = create(desc);
  _loaded.emplace(&desc, node);
  return node;
}

SceneNode *SceneLoader::create(const NodeDesc &desc) {
  if (std::find(_loading.begin(), _loading.end(), &desc) != _loading.end())
    throw SceneError{desc.location, desc.describe() + " contains itself"};
  PluginFactory factory = PluginRegistry::find(desc.kind, desc.plugin);
  if (!factory)
    throw SceneError{desc.location, "unknown " + std::string(tag_name(desc.kind)) +
                                        " plugin '" + desc.plugin + "'; " +
                                        list(PluginRegistry::names(desc.kind))};
  _loading.push_back(&desc);
  Properties props{desc};
  std::unique_ptr<SceneNode> node;
  try {
    node = factory(*this, props);
  } catch (const SceneError &) {
    _loading.pop_back();
    throw;
  } catch (const MeshLoadError &e) {
    _loading.pop_back();
    throw SceneError{desc.location, desc.describe() + ": " + e.what()};
  } catch (const std::exception &e) {
    _loading.pop_back();
    throw SceneError{desc.location, desc.describe() + ": " + e.what()};
  }
  _loading.pop_back();
  props.check_all_queried();
  _nodes.push_back(std::move(node));
  return _nodes.back().get();
}

const Texture *SceneLoader::load_texture(const Properties &props, std::string_view name,
                                         std::optional<float3> fallback, SpectrumUsage usage) {
  const Property *p = props.find(name);
  if (!p) {
    if (!fallback)
      props.error(props.desc().describe() + " needs the property '" + std::string(name) +
                  "' (a colour, spectrum, number or texture)");
    // Constants made from defaults are owned like the others, keyed by the
    // node (they have no property).
    auto texture = std::make_unique<ConstantTexture>(Properties{props.desc()}, *fallback);
    const Texture *t = texture.get();
    _nodes.push_back(std::move(texture));
    return t;
  }
  p->queried = true;
  switch (p->type()) {
  case PropertyType::NODE: {
    const NodeDesc &nested = *std::get<std::shared_ptr<NodeDesc>>(p->value);
    if (nested.kind != NodeKind::TEXTURE)
      throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                        props.desc().describe() + " is a " + nested.describe() +
                                        ", expected a texture, colour or number"};
    return load<Texture>(nested);
  }
  case PropertyType::FLOAT:
  case PropertyType::INTEGER:
  case PropertyType::RGB:
  case PropertyType::SPECTRUM: {
    if (auto it = _constants.find(p); it != _constants.end())
      return it->second;
    double3 rgb = to_linear_srgb(p->value, usage);
    if (usage == SpectrumUsage::EMISSION && (rgb.x < 0 || rgb.y < 0 || rgb.z < 0))
      throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                        props.desc().describe() + " is negative"};
    auto texture = std::make_unique<ConstantTexture>(Properties{props.desc()}, to_float3(rgb));
    const Texture *t = texture.get();
    _nodes.push_back(std::move(texture));
    _constants.emplace(p, t);
    return t;
  }
  default:
    throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                      props.desc().describe() + " is " +
                                      std::string(type_name(p->type())) +
                                      ", expected a colour, spectrum, number or texture"};
  }
}

float3 SceneLoader::load_color(const Properties &props, std::string_view name, float3 fallback,
                               SpectrumUsage usage) {
  const Property *p = props.find(name);
  if (!p)
    return fallback;
  p->queried = true;
  switch (p->type()) {
  case PropertyType::FLOAT:
  case PropertyType::INTEGER:
  case PropertyType::RGB:
  case PropertyType::SPECTRUM: return to_float3(to_linear_srgb(p->value, usage));
  default:
    throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                      props.desc().describe() + " is " +
                                      std::string(type_name(p->type())) +
                                      ", expected a constant colour, spectrum or number"};
  }
}

Light *SceneLoader::load_area_light(const NodeDesc &desc, const Shape *shape) {
  const Shape *previous = _area_light_shape;
  _area_light_shape = shape;
  _attached_area_lights.insert(&desc);
  try {
    SceneNode *node = create(desc);
    _area_light_shape = previous;
    Light *light = dynamic_cast<Light *>(node);
    if (!light)
      throw SceneError{desc.location, desc.describe() + " is not an emitter"};
    return light;
  } catch (...) {
    _area_light_shape = previous;
    throw;
  }
}

// --- Scene --------------------------------------------------------------------

Scene::Scene(SceneDescription description, std::string name)
    : _description{std::move(description)}, _name{std::move(name)} {}

std::unique_ptr<Scene> Scene::load(const std::filesystem::path &file,
                                   std::span<const SceneParameter> parameters) {
  auto start = std::chrono::steady_clock::now();
  SceneDescription description = parse_mitsuba_xml(file, parameters);
  std::unique_ptr<Scene> scene{new Scene{std::move(description), file.stem().string()}};
  scene->_statistics.parse_seconds = seconds_since(start);
  scene->instantiate();
  return scene;
}

std::unique_ptr<Scene> Scene::load_string(std::string_view text, std::string_view name,
                                          const std::filesystem::path &directory,
                                          std::span<const SceneParameter> parameters) {
  auto start = std::chrono::steady_clock::now();
  SceneDescription description = parse_mitsuba_xml_string(text, name, directory, parameters);
  std::unique_ptr<Scene> scene{new Scene{std::move(description), std::string(name)}};
  scene->_statistics.parse_seconds = seconds_since(start);
  scene->instantiate();
  return scene;
}

void Scene::instantiate() {
  auto start = std::chrono::steady_clock::now();
  const NodeDesc &root = *_description.root;
  std::vector<const Light *> other_lights;
  for (const Property &p : root.properties) {
    p.queried = true;
    const NodeDesc &desc = *std::get<std::shared_ptr<NodeDesc>>(p.value);
    switch (desc.kind) {
    case NodeKind::SENSOR: {
      Camera *camera = _loader.load<Camera>(desc);
      // Mitsuba renders the first sensor; the others are loaded (and so
      // checked) but not rendered.
      if (!_camera)
        _camera = camera;
      break;
    }
    case NodeKind::INTEGRATOR:
      if (_integrator)
        throw SceneError{desc.location, "the scene has a second <integrator> (the first is at " +
                                            _integrator->location().to_string() + ")"};
      _integrator = _loader.load<Integrator>(desc);
      break;
    case NodeKind::SHAPE: {
      Shape *shape = _loader.load<Shape>(desc);
      if (!shape->is_group())
        shape->append_instances(_instances, Transform{});
      break;
    }
    case NodeKind::EMITTER:
      // Top-level area emitters exist through the shapes that reference
      // them (checked below).
      if (SceneLoader::is_shape_emitter(desc.plugin))
        break;
      other_lights.push_back(_loader.load<Light>(desc));
      break;
    default:
      // Materials, textures and the like declared at the top level are
      // created (and so checked) even if nothing uses them, as in Mitsuba.
      (void)_loader.load_node(desc);
      break;
    }
  }
  // An area emitter declared at the top level that no shape took.
  for (const Property &p : root.properties) {
    const NodeDesc &desc = *std::get<std::shared_ptr<NodeDesc>>(p.value);
    if (desc.kind != NodeKind::EMITTER || !SceneLoader::is_shape_emitter(desc.plugin))
      continue;
    bool referenced = _loader.attached_area_lights().contains(&desc);
    if (!referenced)
      throw SceneError{desc.location, "the '" + desc.plugin + "' emitter" +
                                          (desc.id.empty() ? std::string{} : " '" + desc.id + "'") +
                                          " is not attached to any shape"};
  }
  if (!_camera)
    throw SceneError{root.location, "the scene has no <sensor>"};
  if (!_integrator) {
    // Mitsuba's default: a path tracer with its default parameters.
    static const NodeDesc default_integrator = [] {
      NodeDesc d;
      d.kind = NodeKind::INTEGRATOR;
      d.plugin = "path";
      return d;
    }();
    _integrator = _loader.load<Integrator>(default_integrator);
  }
  for (const ShapeInstance &instance : _instances)
    if (instance.emitter)
      _lights.push_back(instance.emitter);
  _lights.insert(_lights.end(), other_lights.begin(), other_lights.end());

  _statistics.load_seconds = seconds_since(start);
  _statistics.files = _description.files.size();
  _statistics.mesh_bytes = _loader.mesh_bytes;
  std::vector<const MeshData *> counted;
  for (const ShapeInstance &instance : _instances) {
    if (!instance.mesh)
      continue;
    _statistics.triangles += instance.mesh->triangles.size();
    if (std::find(counted.begin(), counted.end(), instance.mesh.get()) == counted.end()) {
      counted.push_back(instance.mesh.get());
      _statistics.vertices += instance.mesh->positions.size();
    }
  }
}

} // namespace luisa::render
