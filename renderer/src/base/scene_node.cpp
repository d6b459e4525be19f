//===- scene_node.cpp - scene descriptions, typed properties, plugins ----===//

#include "luisa/render/base/scene_node.h"

#include <algorithm>
#include <map>
#include <mutex>
#include <sstream>

namespace luisa::render {

std::string SceneLocation::to_string() const {
  if (file.empty())
    return "<scene>";
  return line ? file + ":" + std::to_string(line) : file;
}

SceneError::SceneError(const SceneLocation &location, const std::string &message)
    : std::runtime_error{location.to_string() + ": error: " + message},
      _location{location}, _message{message} {}

std::string_view tag_name(NodeKind kind) noexcept {
  switch (kind) {
  case NodeKind::SCENE: return "scene";
  case NodeKind::SENSOR: return "sensor";
  case NodeKind::FILM: return "film";
  case NodeKind::FILTER: return "rfilter";
  case NodeKind::SAMPLER: return "sampler";
  case NodeKind::INTEGRATOR: return "integrator";
  case NodeKind::SHAPE: return "shape";
  case NodeKind::BSDF: return "bsdf";
  case NodeKind::TEXTURE: return "texture";
  case NodeKind::EMITTER: return "emitter";
  case NodeKind::MEDIUM: return "medium";
  case NodeKind::PHASE: return "phase";
  case NodeKind::VOLUME: return "volume";
  case NodeKind::SPECTRUM: return "spectrum";
  }
  return "?";
}

std::optional<NodeKind> node_kind_of_tag(std::string_view tag) noexcept {
  for (uint8_t k = 0; k <= static_cast<uint8_t>(NodeKind::SPECTRUM); ++k)
    if (tag_name(static_cast<NodeKind>(k)) == tag)
      return static_cast<NodeKind>(k);
  return std::nullopt;
}

std::string_view type_name(PropertyType type) noexcept {
  switch (type) {
  case PropertyType::BOOLEAN: return "boolean";
  case PropertyType::INTEGER: return "integer";
  case PropertyType::FLOAT: return "float";
  case PropertyType::STRING: return "string";
  case PropertyType::RGB: return "rgb";
  case PropertyType::SPECTRUM: return "spectrum";
  case PropertyType::POINT: return "point";
  case PropertyType::VECTOR: return "vector";
  case PropertyType::TRANSFORM: return "transform";
  case PropertyType::NODE: return "nested plugin";
  }
  return "?";
}

const Property *NodeDesc::find(std::string_view name) const noexcept {
  for (const Property &p : properties)
    if (!p.name.empty() && p.name == name)
      return &p;
  return nullptr;
}

std::string NodeDesc::describe() const {
  std::string s{tag_name(kind)};
  if (!plugin.empty())
    s += " '" + plugin + "'";
  if (!id.empty())
    s += " (id '" + id + "')";
  return s;
}

// --- Properties -------------------------------------------------------------

void Properties::asked(std::string_view name) const {
  if (std::find(_asked.begin(), _asked.end(), name) == _asked.end())
    _asked.emplace_back(name);
}

const Property *Properties::find(std::string_view name) const noexcept {
  try {
    asked(name);
  } catch (...) {
  }
  return _desc->find(name);
}

bool Properties::has(std::string_view name) const noexcept {
  const Property *p = find(name);
  if (p)
    p->queried = true;
  return p != nullptr;
}

PropertyType Properties::type(std::string_view name) const {
  const Property *p = find(name);
  if (!p)
    error("missing property '" + std::string(name) + "'");
  return p->type();
}

SceneLocation Properties::location(std::string_view name) const {
  const Property *p = find(name);
  return p ? p->location : _desc->location;
}

void Properties::error(std::string_view name, const std::string &message) const {
  throw SceneError{location(name), message};
}

void Properties::error(const std::string &message) const {
  throw SceneError{_desc->location, message};
}

const Property *Properties::optional(std::string_view name, PropertyType type) const {
  const Property *p = find(name);
  if (!p)
    return nullptr;
  p->queried = true;
  bool ok = p->type() == type ||
            (type == PropertyType::FLOAT && p->type() == PropertyType::INTEGER);
  if (!ok)
    throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                      _desc->describe() + " is " +
                                      std::string(type_name(p->type())) + ", expected " +
                                      std::string(type_name(type))};
  return p;
}

const Property &Properties::require(std::string_view name, PropertyType type) const {
  const Property *p = optional(name, type);
  if (!p)
    error(_desc->describe() + " needs the " + std::string(type_name(type)) +
          " property '" + std::string(name) + "'");
  return *p;
}

bool Properties::get_bool(std::string_view name) const {
  return std::get<bool>(require(name, PropertyType::BOOLEAN).value);
}
bool Properties::get_bool(std::string_view name, bool fallback) const {
  const Property *p = optional(name, PropertyType::BOOLEAN);
  return p ? std::get<bool>(p->value) : fallback;
}
int64_t Properties::get_int(std::string_view name) const {
  return std::get<int64_t>(require(name, PropertyType::INTEGER).value);
}
int64_t Properties::get_int(std::string_view name, int64_t fallback) const {
  const Property *p = optional(name, PropertyType::INTEGER);
  return p ? std::get<int64_t>(p->value) : fallback;
}

namespace {
double as_double(const Property &p) {
  if (p.type() == PropertyType::INTEGER)
    return static_cast<double>(std::get<int64_t>(p.value));
  return std::get<double>(p.value);
}
} // namespace

double Properties::get_float(std::string_view name) const {
  return as_double(require(name, PropertyType::FLOAT));
}
double Properties::get_float(std::string_view name, double fallback) const {
  const Property *p = optional(name, PropertyType::FLOAT);
  return p ? as_double(*p) : fallback;
}
std::string Properties::get_string(std::string_view name) const {
  return std::get<std::string>(require(name, PropertyType::STRING).value);
}
std::string Properties::get_string(std::string_view name, std::string_view fallback) const {
  const Property *p = optional(name, PropertyType::STRING);
  return p ? std::get<std::string>(p->value) : std::string(fallback);
}

std::string Properties::get_choice(std::string_view name, std::string_view fallback,
                                   std::span<const std::string_view> choices) const {
  std::string value = get_string(name, fallback);
  if (std::find(choices.begin(), choices.end(), value) != choices.end())
    return value;
  std::string list;
  for (std::string_view c : choices)
    list += (list.empty() ? "'" : ", '") + std::string(c) + "'";
  error(name, "property '" + std::string(name) + "' of " + _desc->describe() + " is '" +
                  value + "'; valid choices: " + list);
}

double3 Properties::get_point(std::string_view name) const {
  return std::get<PointValue>(require(name, PropertyType::POINT).value).value;
}
double3 Properties::get_point(std::string_view name, double3 fallback) const {
  const Property *p = optional(name, PropertyType::POINT);
  return p ? std::get<PointValue>(p->value).value : fallback;
}
double3 Properties::get_vector(std::string_view name) const {
  return std::get<VectorValue>(require(name, PropertyType::VECTOR).value).value;
}
double3 Properties::get_vector(std::string_view name, double3 fallback) const {
  const Property *p = optional(name, PropertyType::VECTOR);
  return p ? std::get<VectorValue>(p->value).value : fallback;
}
Transform Properties::get_transform(std::string_view name) const {
  return std::get<Transform>(require(name, PropertyType::TRANSFORM).value);
}
Transform Properties::get_transform(std::string_view name, const Transform &fallback) const {
  const Property *p = optional(name, PropertyType::TRANSFORM);
  return p ? std::get<Transform>(p->value) : fallback;
}

std::filesystem::path Properties::get_file(std::string_view name) const {
  namespace fs = std::filesystem;
  const Property &p = require(name, PropertyType::STRING);
  fs::path file = std::get<std::string>(p.value);
  if (file.empty())
    error(name, "property '" + std::string(name) + "' of " + _desc->describe() +
                    " is an empty file name");
  std::vector<fs::path> tried;
  auto usable = [](const fs::path &f) {
    std::error_code ec;
    return fs::is_regular_file(f, ec);
  };
  if (file.is_absolute()) {
    if (usable(file))
      return file;
    tried.push_back(file);
  } else {
    // Mitsuba's resolver (the <path> entries, then the scene's directory),
    // then the directory of the file that declares the property.
    std::vector<fs::path> dirs;
    if (_desc->search_paths)
      dirs.insert(dirs.end(), _desc->search_paths->begin(), _desc->search_paths->end());
    if (!p.location.file.empty())
      dirs.push_back(fs::path(p.location.file).parent_path());
    for (const fs::path &dir : dirs) {
      fs::path candidate = dir / file;
      if (usable(candidate))
        return candidate.lexically_normal();
      tried.push_back(candidate.lexically_normal());
    }
  }
  std::string where;
  for (const fs::path &t : tried)
    where += "\n  " + t.string();
  error(name, "file '" + file.string() + "' (property '" + std::string(name) + "' of " +
                  _desc->describe() + ") not found; looked for" + where);
}

std::vector<const NodeDesc *> Properties::nodes(NodeKind kind) const {
  asked("<" + std::string(tag_name(kind)) + ">");
  std::vector<const NodeDesc *> result;
  for (const Property &p : _desc->properties) {
    if (p.type() != PropertyType::NODE)
      continue;
    const auto &node = std::get<std::shared_ptr<NodeDesc>>(p.value);
    if (node && node->kind == kind) {
      p.queried = true;
      result.push_back(node.get());
    }
  }
  return result;
}

const NodeDesc *Properties::node(std::string_view name, NodeKind kind) const {
  const Property *p = optional(name, PropertyType::NODE);
  if (!p)
    return nullptr;
  const auto &node = std::get<std::shared_ptr<NodeDesc>>(p->value);
  if (node->kind != kind)
    throw SceneError{p->location, "property '" + std::string(name) + "' of " +
                                      _desc->describe() + " is a " + node->describe() +
                                      ", expected a " + std::string(tag_name(kind))};
  return node.get();
}

void Properties::check_all_queried() const {
  std::vector<const Property *> unused;
  for (const Property &p : _desc->properties)
    if (!p.queried)
      unused.push_back(&p);
  if (unused.empty())
    return;
  std::ostringstream message;
  message << _desc->describe() << " does not use "
          << (unused.size() == 1 ? "this property" : "these properties") << ":";
  for (const Property *p : unused) {
    message << "\n  " << p->location.to_string() << ": " << type_name(p->type());
    if (p->type() == PropertyType::NODE)
      message << " " << std::get<std::shared_ptr<NodeDesc>>(p->value)->describe();
    if (!p->name.empty())
      message << " '" << p->name << "'";
  }
  if (!_asked.empty()) {
    message << "\n" << _desc->describe() << " reads:";
    for (const std::string &name : _asked)
      message << " " << name;
  } else {
    message << "\n" << _desc->describe() << " takes no parameters";
  }
  throw SceneError{unused.front()->location, message.str()};
}

// --- PluginRegistry ---------------------------------------------------------

namespace {
struct Registry {
  std::mutex mutex;
  std::map<std::pair<NodeKind, std::string>, PluginFactory, std::less<>> factories;
};
Registry &registry() {
  static Registry r;
  return r;
}
} // namespace

bool PluginRegistry::add(NodeKind kind, std::string_view name, PluginFactory factory) {
  Registry &r = registry();
  std::lock_guard lock{r.mutex};
  return r.factories.emplace(std::pair{kind, std::string(name)}, factory).second;
}

PluginFactory PluginRegistry::find(NodeKind kind, std::string_view name) {
  Registry &r = registry();
  std::lock_guard lock{r.mutex};
  auto it = r.factories.find(std::pair{kind, std::string(name)});
  return it == r.factories.end() ? nullptr : it->second;
}

std::vector<std::string> PluginRegistry::names(NodeKind kind) {
  Registry &r = registry();
  std::lock_guard lock{r.mutex};
  std::vector<std::string> names;
  for (const auto &[key, factory] : r.factories)
    if (key.first == kind)
      names.push_back(key.second);
  return names;
}

} // namespace luisa::render
