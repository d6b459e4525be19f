//===- scene_node.h - scene descriptions, typed properties, plugins -*- C++ -*-===//
//
// A scene file becomes a tree of NodeDesc (what the file says: a plugin kind
// and name, an id, typed properties with their file and line), and each
// NodeDesc becomes a SceneNode: a plugin found by kind and name in the
// PluginRegistry, constructed from a Properties view of its description.
// Plugins read their parameters through Properties, which knows which were
// read; a parameter no plugin reads is an error naming its file and line, as
// in Mitsuba 3.
//
//   class Diffuse final : public Material {
//   public:
//     Diffuse(SceneLoader &loader, const Properties &props)
//         : Material{props}, _reflectance{loader.load_texture(props, "reflectance", 0.5f)} {}
//   };
//   LUISA_RENDER_PLUGIN(BSDF, "diffuse", Diffuse)
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/transform.h"

#include <luisa/core/basic_types.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace luisa::render {

/// Where something was written: a file and a 1-based line (0: unknown).
struct SceneLocation {
  std::string file;
  uint32_t line = 0;
  [[nodiscard]] std::string to_string() const;
};

/// A bad scene: "FILE:LINE: error: MESSAGE".
class SceneError : public std::runtime_error {
public:
  SceneError(const SceneLocation &location, const std::string &message);
  [[nodiscard]] const SceneLocation &location() const noexcept { return _location; }
  /// The message without the location prefix.
  [[nodiscard]] const std::string &message() const noexcept { return _message; }

private:
  SceneLocation _location;
  std::string _message;
};

/// The plugin kinds, named by their XML tags.
enum class NodeKind : uint8_t {
  SCENE,
  SENSOR,
  FILM,
  FILTER,     // <rfilter>
  SAMPLER,
  INTEGRATOR,
  SHAPE,
  BSDF,
  TEXTURE,
  EMITTER,
  MEDIUM,
  PHASE,
  VOLUME,
  SPECTRUM,
};
[[nodiscard]] std::string_view tag_name(NodeKind kind) noexcept;
[[nodiscard]] std::optional<NodeKind> node_kind_of_tag(std::string_view tag) noexcept;

struct RgbValue {
  double3 value;
};
/// `<spectrum>`: wavelength (nm) and value pairs, or one value for every
/// wavelength (`wavelengths` empty).
struct SpectrumValue {
  std::vector<double> wavelengths;
  std::vector<double> values;
  [[nodiscard]] bool is_uniform() const noexcept { return wavelengths.empty(); }
};
struct PointValue {
  double3 value;
};
struct VectorValue {
  double3 value;
};

class NodeDesc;

enum class PropertyType : uint8_t {
  BOOLEAN, INTEGER, FLOAT, STRING, RGB, SPECTRUM, POINT, VECTOR, TRANSFORM, NODE,
};
[[nodiscard]] std::string_view type_name(PropertyType type) noexcept;

using PropertyValue =
    std::variant<bool, int64_t, double, std::string, RgbValue, SpectrumValue, PointValue,
                 VectorValue, Transform, std::shared_ptr<NodeDesc>>;

struct Property {
  std::string name;
  PropertyValue value;
  SceneLocation location;
  /// For a `<ref>`: the id it names (resolved into `value` after parsing).
  std::string reference;
  mutable bool queried = false;
  [[nodiscard]] PropertyType type() const noexcept {
    return static_cast<PropertyType>(value.index());
  }
};

/// One plugin instance as the scene file describes it.
class NodeDesc {
public:
  NodeKind kind = NodeKind::SCENE;
  std::string plugin;  // the `type` attribute
  std::string id;      // the `id` attribute, or empty
  SceneLocation location;
  /// In file order; nested plugins and references are NODE properties
  /// (unnamed ones have an empty name).
  std::vector<Property> properties;
  /// Directories file names are resolved against, as Mitsuba's resolver:
  /// the scene's `<path>` entries, newest first, then the scene's directory.
  /// (The list grows while the file is read; every node shares it.)
  std::shared_ptr<const std::vector<std::filesystem::path>> search_paths;

  [[nodiscard]] const Property *find(std::string_view name) const noexcept;
  /// "bsdf 'diffuse' (id 'white')" for messages.
  [[nodiscard]] std::string describe() const;
};

/// The properties of one NodeDesc as its plugin reads them. Getters without
/// a default throw a SceneError when the property is missing; every getter
/// throws one when the property has another type. A property read by any
/// getter (or `has`) is marked queried.
class Properties {
public:
  explicit Properties(const NodeDesc &desc) noexcept : _desc{&desc} {}

  [[nodiscard]] const NodeDesc &desc() const noexcept { return *_desc; }
  [[nodiscard]] const std::string &plugin() const noexcept { return _desc->plugin; }
  [[nodiscard]] const std::string &id() const noexcept { return _desc->id; }
  [[nodiscard]] const SceneLocation &location() const noexcept { return _desc->location; }

  [[nodiscard]] bool has(std::string_view name) const noexcept;
  [[nodiscard]] PropertyType type(std::string_view name) const;
  [[nodiscard]] SceneLocation location(std::string_view name) const;
  [[nodiscard]] const Property *find(std::string_view name) const noexcept;

  [[nodiscard]] bool get_bool(std::string_view name) const;
  [[nodiscard]] bool get_bool(std::string_view name, bool fallback) const;
  [[nodiscard]] int64_t get_int(std::string_view name) const;
  [[nodiscard]] int64_t get_int(std::string_view name, int64_t fallback) const;
  /// Integers are accepted too.
  [[nodiscard]] double get_float(std::string_view name) const;
  [[nodiscard]] double get_float(std::string_view name, double fallback) const;
  [[nodiscard]] std::string get_string(std::string_view name) const;
  [[nodiscard]] std::string get_string(std::string_view name, std::string_view fallback) const;
  /// A string property that must be one of `choices` (listed in the error).
  [[nodiscard]] std::string get_choice(std::string_view name, std::string_view fallback,
                                       std::span<const std::string_view> choices) const;
  [[nodiscard]] double3 get_point(std::string_view name) const;
  [[nodiscard]] double3 get_point(std::string_view name, double3 fallback) const;
  [[nodiscard]] double3 get_vector(std::string_view name) const;
  [[nodiscard]] double3 get_vector(std::string_view name, double3 fallback) const;
  [[nodiscard]] Transform get_transform(std::string_view name) const;
  [[nodiscard]] Transform get_transform(std::string_view name, const Transform &fallback) const;
  /// A file name resolved against the search paths; a missing file is an
  /// error at the property naming every place looked in.
  [[nodiscard]] std::filesystem::path get_file(std::string_view name) const;

  /// The nested plugins of `kind` (named or not), in file order.
  [[nodiscard]] std::vector<const NodeDesc *> nodes(NodeKind kind) const;
  /// The nested plugin called `name`, which must be of `kind`; null if absent.
  [[nodiscard]] const NodeDesc *node(std::string_view name, NodeKind kind) const;

  /// A SceneError at the property `name` (at the node if it has none).
  [[noreturn]] void error(std::string_view name, const std::string &message) const;
  [[noreturn]] void error(const std::string &message) const;

  /// Throws a SceneError listing the properties no getter read.
  void check_all_queried() const;

private:
  const Property &require(std::string_view name, PropertyType type) const;
  const Property *optional(std::string_view name, PropertyType type) const;
  void asked(std::string_view name) const;

  const NodeDesc *_desc;
  /// The names the plugin asked for, present or not: its parameters, which
  /// the message about unused properties lists.
  mutable std::vector<std::string> _asked;
};

/// The base of every plugin instance.
class SceneNode {
public:
  explicit SceneNode(const Properties &props)
      : _kind{props.desc().kind}, _plugin{props.plugin()}, _id{props.id()},
        _location{props.location()} {}
  virtual ~SceneNode() = default;
  SceneNode(const SceneNode &) = delete;
  SceneNode &operator=(const SceneNode &) = delete;

  [[nodiscard]] NodeKind kind() const noexcept { return _kind; }
  [[nodiscard]] const std::string &plugin() const noexcept { return _plugin; }
  [[nodiscard]] const std::string &id() const noexcept { return _id; }
  [[nodiscard]] const SceneLocation &location() const noexcept { return _location; }

private:
  NodeKind _kind;
  std::string _plugin;
  std::string _id;
  SceneLocation _location;
};

class SceneLoader;

using PluginFactory = std::unique_ptr<SceneNode> (*)(SceneLoader &, const Properties &);

/// Plugins by kind and name. Each plugin file registers itself with
/// LUISA_RENDER_PLUGIN at static initialization.
class PluginRegistry {
public:
  static bool add(NodeKind kind, std::string_view name, PluginFactory factory);
  [[nodiscard]] static PluginFactory find(NodeKind kind, std::string_view name);
  /// The registered names of a kind, sorted (for "valid choices" messages).
  [[nodiscard]] static std::vector<std::string> names(NodeKind kind);
};

} // namespace luisa::render

#define LUISA_RENDER_PLUGIN_CONCAT2(a, b) a##b
#define LUISA_RENDER_PLUGIN_CONCAT(a, b) LUISA_RENDER_PLUGIN_CONCAT2(a, b)
/// Registers the plugin class `CLASS` (constructed from a SceneLoader and
/// its Properties) as the plugin `NAME` of kind NodeKind::KIND.
#define LUISA_RENDER_PLUGIN(KIND, NAME, ...)                                              \
  namespace {                                                                            \
  [[maybe_unused]] const bool LUISA_RENDER_PLUGIN_CONCAT(luisa_render_plugin_, __LINE__) = \
      ::luisa::render::PluginRegistry::add(                                              \
          ::luisa::render::NodeKind::KIND, NAME,                                         \
          [](::luisa::render::SceneLoader &loader, const ::luisa::render::Properties &props) \
              -> std::unique_ptr<::luisa::render::SceneNode> {                           \
            return std::make_unique<__VA_ARGS__>(loader, props);                         \
          });                                                                            \
  }
