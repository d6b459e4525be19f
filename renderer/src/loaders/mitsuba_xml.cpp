//===- mitsuba_xml.cpp - Mitsuba 3 scene files -----------------------------===//
//
// One pass over the XML tree (pugixml) builds the NodeDesc tree: parameters
// are substituted into attribute values as elements are read (so a
// `<default>` applies from where it is written on, as in Mitsuba), includes
// are read in place, and `<ref>`s are resolved once the whole scene has been
// read, since Mitsuba allows a reference to an id declared further down.
//
//===----------------------------------------------------------------------===//

#include "luisa/render/loaders/mitsuba_xml.h"

#include <pugixml.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace luisa::render {

namespace fs = std::filesystem;

namespace {

/// Scene files larger than this are refused (a scene names its bulk data
/// in mesh and image files; a huge XML file is a mistake or an attack).
constexpr uintmax_t max_xml_bytes = 256u << 20;
constexpr size_t max_include_depth = 15;
/// Elements nest at most this deep, and references chain at most this far:
/// deeper input is refused rather than allowed to exhaust the stack.
constexpr size_t max_nesting = 256;

struct SourceText {
  std::string name;  // as shown in messages
  fs::path directory;
  std::string text;
  std::vector<size_t> line_starts;

  SourceText(std::string n, fs::path dir, std::string t)
      : name{std::move(n)}, directory{std::move(dir)}, text{std::move(t)} {
    line_starts.push_back(0);
    for (size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n')
        line_starts.push_back(i + 1);
  }
  [[nodiscard]] uint32_t line_of(ptrdiff_t offset) const {
    if (offset < 0)
      return 0;
    auto it = std::upper_bound(line_starts.begin(), line_starts.end(), size_t(offset));
    return static_cast<uint32_t>(it - line_starts.begin());
  }
  [[nodiscard]] SceneLocation at(const pugi::xml_node &node) const {
    return {name, line_of(node.offset_debug())};
  }
};

struct ReferenceSite {
  NodeDesc *node;
  size_t property;
};

class Parser {
public:
  explicit Parser(std::span<const SceneParameter> parameters)
      : _search_paths{std::make_shared<std::vector<fs::path>>()} {
    for (const auto &[name, value] : parameters) {
      if (!valid_parameter_name(name))
        throw SceneError{{}, "-D " + name + "=" + value +
                                 ": a parameter name is letters, digits and '_', "
                                 "not starting with a digit"};
      _parameters[name] = value;
      _given.insert(name);
    }
  }

  SceneDescription parse_file(const fs::path &file) {
    std::error_code ec;
    fs::path absolute = fs::absolute(file, ec);
    if (ec)
      absolute = file;
    SourceText source{file.string(), absolute.parent_path(), read_file(file, {})};
    _files.push_back(absolute.lexically_normal());
    _include_stack.push_back(fs::weakly_canonical(absolute, ec));
    _search_paths->push_back(source.directory);
    return finish(parse_root(source));
  }

  SceneDescription parse_string(std::string_view text, std::string_view name,
                                const fs::path &directory) {
    SourceText source{std::string(name), directory, std::string(text)};
    _search_paths->push_back(directory);
    return finish(parse_root(source));
  }

private:
  static bool valid_parameter_name(std::string_view name) {
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0])))
      return false;
    return std::all_of(name.begin(), name.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    });
  }

  static std::string read_file(const fs::path &file, const SceneLocation &from) {
    std::error_code ec;
    auto status = fs::status(file, ec);
    if (ec || !fs::exists(status))
      throw SceneError{from, "scene file '" + file.string() + "' not found"};
    if (!fs::is_regular_file(status))
      throw SceneError{from, "'" + file.string() + "' is not a regular file"};
    uintmax_t size = fs::file_size(file, ec);
    if (ec || size > max_xml_bytes)
      throw SceneError{from, "scene file '" + file.string() + "' is larger than " +
                                 std::to_string(max_xml_bytes >> 20) + " MiB"};
    std::ifstream in{file, std::ios::binary};
    if (!in)
      throw SceneError{from, "cannot read scene file '" + file.string() + "'"};
    std::string text(static_cast<size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(size));
    if (!in)
      throw SceneError{from, "cannot read scene file '" + file.string() + "'"};
    return text;
  }

  /// Parses `source` as XML and returns its root element, which must be a
  /// versioned <scene>. The document is kept alive in `_documents`.
  pugi::xml_node load_document(const SourceText &source) {
    auto document = std::make_unique<pugi::xml_document>();
    pugi::xml_parse_result result = document->load_buffer(
        source.text.data(), source.text.size(), pugi::parse_default, pugi::encoding_utf8);
    if (!result)
      throw SceneError{{source.name, source.line_of(result.offset)},
                       std::string("malformed XML: ") + result.description()};
    pugi::xml_node root = document->document_element();
    if (!root || std::string_view(root.name()) != "scene")
      throw SceneError{{source.name, root ? source.line_of(root.offset_debug()) : 1u},
                       std::string("the root element is <") + (root ? root.name() : "") +
                           ">, expected <scene>"};
    _documents.push_back(std::move(document));
    return root;
  }

  void check_version(const pugi::xml_node &root, const SourceText &source) {
    SceneLocation loc = source.at(root);
    pugi::xml_attribute version = root.attribute("version");
    if (!version)
      throw SceneError{loc, "<scene> has no 'version' attribute (e.g. version=\"3.0.0\")"};
    int major = -1, minor = 0, patch = 0;
    char extra = 0;
    int n = std::sscanf(version.value(), "%d.%d.%d%c", &major, &minor, &patch, &extra);
    if (n != 3 || major < 0 || minor < 0 || patch < 0)
      throw SceneError{loc, std::string("invalid version number '") + version.value() +
                                "' (expected MAJOR.MINOR.PATCH)"};
    if (major > 3)
      throw SceneError{loc, std::string("scene version ") + version.value() +
                                " is newer than the newest this reader knows (3.x)"};
    // Mitsuba 0.x named parameters in camelCase; reading them as snake_case
    // is Mitsuba 3's own upgrade of such scenes.
    _upgrade = major < 2;
  }

  std::shared_ptr<NodeDesc> parse_root(const SourceText &source) {
    pugi::xml_node root = load_document(source);
    check_version(root, source);
    check_attributes(root, source, {"version"});
    auto scene = std::make_shared<NodeDesc>();
    scene->kind = NodeKind::SCENE;
    scene->location = source.at(root);
    scene->search_paths = _search_paths;
    parse_children(root, *scene, source);
    return scene;
  }

  SceneDescription finish(std::shared_ptr<NodeDesc> root) {
    for (const ReferenceSite &site : _references) {
      Property &p = site.node->properties[site.property];
      auto it = _ids.find(p.reference);
      if (it == _ids.end()) {
        std::string known;
        for (const auto &[id, node] : _ids)
          known += (known.empty() ? "" : ", ") + id;
        throw SceneError{p.location, "reference to unknown id '" + p.reference + "'" +
                                         (known.empty() ? " (the scene declares no ids)"
                                                        : " (declared ids: " + known + ")")};
      }
      p.value = it->second;
    }
    check_reference_cycles(*root);
    for (const std::string &name : _given)
      if (!_used.contains(name))
        throw SceneError{root->location, "parameter '" + name +
                                             "' (given with -D) is not used by the scene"};
    return SceneDescription{std::move(root), std::move(_files)};
  }

  void check_reference_cycles(const NodeDesc &root) {
    std::map<const NodeDesc *, int> state; // 1: on the stack, 2: done
    std::vector<const NodeDesc *> stack;
    auto visit = [&](auto &self, const NodeDesc &node) -> void {
      if (stack.size() > max_nesting)
        throw SceneError{node.location, "plugins nest (through references) deeper than " +
                                            std::to_string(max_nesting)};
      state[&node] = 1;
      stack.push_back(&node);
      for (const Property &p : node.properties) {
        if (p.type() != PropertyType::NODE)
          continue;
        const NodeDesc *child = std::get<std::shared_ptr<NodeDesc>>(p.value).get();
        int s = state[child];
        if (s == 1) {
          std::string chain;
          auto from = std::find(stack.begin(), stack.end(), child);
          for (auto i = from; i != stack.end(); ++i)
            chain += (*i)->describe() + " -> ";
          throw SceneError{p.location, "reference cycle: " + chain + child->describe()};
        }
        if (s == 0)
          self(self, *child);
      }
      stack.pop_back();
      state[&node] = 2;
    };
    visit(visit, root);
  }

  // --- attributes and values ------------------------------------------------

  static void check_attributes(const pugi::xml_node &node, const SourceText &source,
                               std::initializer_list<std::string_view> allowed) {
    for (pugi::xml_attribute a : node.attributes()) {
      std::string_view name = a.name();
      if (std::find(allowed.begin(), allowed.end(), name) != allowed.end())
        continue;
      std::string list;
      for (std::string_view v : allowed)
        list += (list.empty() ? "'" : ", '") + std::string(v) + "'";
      throw SceneError{source.at(node), "unexpected attribute '" + std::string(name) +
                                            "' in <" + node.name() + ">" +
                                            (list.empty() ? " (it takes none)"
                                                          : "; valid: " + list)};
    }
  }

  /// The attribute's value with `$name` parameters substituted.
  std::string substitute(std::string_view value, const SceneLocation &loc) {
    std::string out;
    for (size_t i = 0; i < value.size();) {
      if (value[i] != '$') {
        out += value[i++];
        continue;
      }
      size_t j = i + 1;
      while (j < value.size() &&
             (std::isalnum(static_cast<unsigned char>(value[j])) || value[j] == '_'))
        ++j;
      std::string name{value.substr(i + 1, j - i - 1)};
      if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) {
        out += value[i++];
        continue;
      }
      auto it = _parameters.find(name);
      if (it == _parameters.end())
        throw SceneError{loc, "undefined parameter '$" + name +
                                  "' (define it with <default name=\"" + name +
                                  "\" value=\"...\"/> or -D " + name + "=...)"};
      _used.insert(name);
      out += it->second;
      i = j;
    }
    return out;
  }

  std::optional<std::string> attribute(const pugi::xml_node &node, const char *name,
                                       const SourceText &source) {
    pugi::xml_attribute a = node.attribute(name);
    if (!a)
      return std::nullopt;
    return substitute(a.value(), source.at(node));
  }

  std::string required(const pugi::xml_node &node, const char *name, const SourceText &source) {
    std::optional<std::string> value = attribute(node, name, source);
    if (!value)
      throw SceneError{source.at(node), std::string("<") + node.name() +
                                            "> needs the attribute '" + name + "'"};
    return *value;
  }

  std::string property_name(const pugi::xml_node &node, const SourceText &source) {
    std::string name = required(node, "name", source);
    if (name.empty())
      throw SceneError{source.at(node), std::string("<") + node.name() + "> has an empty name"};
    return upgraded(name);
  }

  std::string upgraded(std::string name) const {
    if (!_upgrade)
      return name;
    std::string out;
    for (char c : name) {
      if (std::isupper(static_cast<unsigned char>(c))) {
        out += '_';
        out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      } else {
        out += c;
      }
    }
    return out;
  }

  static double parse_double(std::string_view token, const SceneLocation &loc,
                             std::string_view what) {
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.front())))
      token.remove_prefix(1);
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back())))
      token.remove_suffix(1);
    if (!token.empty() && token.front() == '+')
      token.remove_prefix(1);
    double value = 0.0;
    auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || ec != std::errc{} || end != token.data() + token.size() ||
        !std::isfinite(value))
      throw SceneError{loc, "'" + std::string(token) + "' is not a finite number (" +
                                std::string(what) + ")"};
    return value;
  }

  static std::vector<double> parse_list(std::string_view text, const SceneLocation &loc,
                                        std::string_view what) {
    std::vector<double> values;
    std::string token;
    auto flush = [&] {
      if (!token.empty())
        values.push_back(parse_double(token, loc, what));
      token.clear();
    };
    for (char c : text) {
      if (c == ',' || std::isspace(static_cast<unsigned char>(c)))
        flush();
      else
        token += c;
    }
    flush();
    return values;
  }

  double3 parse_triple(const pugi::xml_node &node, const SourceText &source,
                       const char *attr, std::string_view what) {
    std::vector<double> v = parse_list(required(node, attr, source), source.at(node), what);
    if (v.size() != 3)
      throw SceneError{source.at(node), std::string(what) + " needs three numbers, got " +
                                            std::to_string(v.size())};
    return {v[0], v[1], v[2]};
  }

  /// x/y/z attributes (each defaulting to `fallback`) or a value attribute
  /// of one or three numbers.
  double3 parse_xyz(const pugi::xml_node &node, const SourceText &source, double fallback,
                    std::string_view what) {
    SceneLocation loc = source.at(node);
    std::optional<std::string> value = attribute(node, "value", source);
    bool has_xyz = node.attribute("x") || node.attribute("y") || node.attribute("z");
    if (value) {
      if (has_xyz)
        throw SceneError{loc, std::string("<") + node.name() +
                                  "> cannot mix the 'value' and 'x'/'y'/'z' attributes"};
      std::vector<double> v = parse_list(*value, loc, what);
      if (v.size() == 1)
        return {v[0], v[0], v[0]};
      if (v.size() != 3)
        throw SceneError{loc, std::string("<") + node.name() +
                                  "> 'value' needs one or three numbers, got " +
                                  std::to_string(v.size())};
      return {v[0], v[1], v[2]};
    }
    double3 r{fallback, fallback, fallback};
    const char *axes[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i)
      if (std::optional<std::string> a = attribute(node, axes[i], source))
        r[i] = parse_double(*a, loc, what);
    return r;
  }

  Transform parse_transform(const pugi::xml_node &node, const SourceText &source) {
    Transform t;
    for (pugi::xml_node op : node.children()) {
      if (op.type() != pugi::node_element) {
        check_text(op, source);
        continue;
      }
      std::string_view tag = op.name();
      SceneLocation loc = source.at(op);
      Transform step;
      if (tag == "translate") {
        check_attributes(op, source, {"x", "y", "z", "value"});
        step = Transform::translate(parse_xyz(op, source, 0.0, "translate"));
      } else if (tag == "scale") {
        check_attributes(op, source, {"x", "y", "z", "value"});
        double3 s = parse_xyz(op, source, 1.0, "scale");
        step = Transform::scale(s);
      } else if (tag == "rotate") {
        check_attributes(op, source, {"x", "y", "z", "value", "angle"});
        double3 axis = parse_xyz(op, source, 0.0, "rotation axis");
        if (!(std::abs(axis.x) + std::abs(axis.y) + std::abs(axis.z) > 0.0))
          throw SceneError{loc, "<rotate> has a zero axis"};
        double angle = parse_double(required(op, "angle", source), loc, "rotation angle");
        step = Transform::rotate(axis, angle);
      } else if (tag == "matrix") {
        check_attributes(op, source, {"value"});
        std::vector<double> v = parse_list(required(op, "value", source), loc, "matrix");
        Transform::Rows rows{};
        rows[3][3] = 1.0;
        if (v.size() == 16) {
          for (int i = 0; i < 16; ++i)
            rows[i / 4][i % 4] = v[i];
        } else if (v.size() == 9) {
          for (int i = 0; i < 9; ++i)
            rows[i / 3][i % 3] = v[i];
        } else {
          throw SceneError{loc, "<matrix> needs 16 (4x4) or 9 (3x3) numbers, got " +
                                    std::to_string(v.size())};
        }
        step = Transform{rows};
      } else if (tag == "lookat" || (_upgrade && tag == "lookAt")) {
        check_attributes(op, source, {"origin", "target", "up"});
        double3 origin = parse_triple(op, source, "origin", "lookat origin");
        double3 target = parse_triple(op, source, "target", "lookat target");
        double3 up{0.0, 1.0, 0.0};
        if (op.attribute("up"))
          up = parse_triple(op, source, "up", "lookat up");
        if (Transform::look_at_is_degenerate(origin, target, up))
          throw SceneError{loc, "<lookat> is degenerate: the target equals the origin, or "
                                "'up' is parallel to the viewing direction"};
        step = Transform::look_at(origin, target, up);
      } else {
        throw SceneError{loc, "unknown transform <" + std::string(tag) +
                                  ">; valid: <translate>, <rotate>, <scale>, <matrix>, <lookat>"};
      }
      t = step * t;
    }
    return t;
  }

  static void check_text(const pugi::xml_node &node, const SourceText &source) {
    if (node.type() != pugi::node_pcdata && node.type() != pugi::node_cdata)
      return;
    std::string_view text = node.value();
    if (std::all_of(text.begin(), text.end(),
                    [](char c) { return std::isspace(static_cast<unsigned char>(c)); }))
      return;
    pugi::xml_node parent = node.parent();
    throw SceneError{source.at(parent), std::string("unexpected text in <") + parent.name() +
                                            ">: '" + std::string(text.substr(0, 40)) + "'"};
  }

  SpectrumValue parse_spectrum(const pugi::xml_node &node, const SourceText &source) {
    SceneLocation loc = source.at(node);
    std::optional<std::string> value = attribute(node, "value", source);
    std::optional<std::string> filename = attribute(node, "filename", source);
    if (value.has_value() == filename.has_value())
      throw SceneError{loc, "<spectrum> needs either a 'value' or a 'filename' attribute"};
    if (filename) {
      fs::path file = *filename;
      if (file.is_relative())
        file = resolve(file, source, loc);
      try {
        return load_spectrum_file(file);
      } catch (const SceneError &e) {
        throw SceneError{loc, e.message()};
      }
    }
    SpectrumValue spectrum;
    if (value->find(':') == std::string::npos) {
      std::vector<double> v = parse_list(*value, loc, "spectrum value");
      if (v.size() != 1)
        throw SceneError{loc, "<spectrum> 'value' is one number or 'wavelength:value' pairs"};
      spectrum.values = v;
      return spectrum;
    }
    std::string item;
    std::istringstream in{*value};
    while (std::getline(in, item, ',')) {
      size_t colon = item.find(':');
      if (colon == std::string::npos)
        throw SceneError{loc, "'" + item + "' in <spectrum> is not 'wavelength:value'"};
      double wavelength = parse_double(std::string_view(item).substr(0, colon), loc,
                                       "spectrum wavelength");
      double v = parse_double(std::string_view(item).substr(colon + 1), loc, "spectrum value");
      if (!spectrum.wavelengths.empty() && wavelength <= spectrum.wavelengths.back())
        throw SceneError{loc, "<spectrum> wavelengths must increase (" +
                                  std::to_string(wavelength) + " after " +
                                  std::to_string(spectrum.wavelengths.back()) + ")"};
      spectrum.wavelengths.push_back(wavelength);
      spectrum.values.push_back(v);
    }
    if (spectrum.wavelengths.size() < 2)
      throw SceneError{loc, "<spectrum> needs at least two 'wavelength:value' pairs"};
    return spectrum;
  }

  /// As Mitsuba's file resolver: the `<path>` entries, newest first, then
  /// the scene's directory; then, beyond Mitsuba, the including file's.
  fs::path resolve(const fs::path &file, const SourceText &source, const SceneLocation &loc) {
    if (file.is_absolute()) {
      std::error_code ec;
      if (fs::exists(file, ec))
        return file;
      throw SceneError{loc, "file '" + file.string() + "' not found"};
    }
    std::vector<fs::path> dirs{_search_paths->begin(), _search_paths->end()};
    dirs.push_back(source.directory);
    std::string tried;
    for (const fs::path &dir : dirs) {
      fs::path candidate = (dir / file).lexically_normal();
      std::error_code ec;
      if (fs::exists(candidate, ec))
        return candidate;
      tried += "\n  " + candidate.string();
    }
    throw SceneError{loc, "file '" + file.string() + "' not found; looked for" + tried};
  }

  // --- elements -------------------------------------------------------------

  void add_property(NodeDesc &parent, Property property) {
    if (!property.name.empty())
      if (const Property *previous = parent.find(property.name))
        throw SceneError{property.location,
                         "property '" + property.name + "' of " + parent.describe() +
                             " is given twice (first at " + previous->location.to_string() + ")"};
    parent.properties.push_back(std::move(property));
  }

  void parse_children(const pugi::xml_node &xml, NodeDesc &parent, const SourceText &source) {
    if (++_depth > max_nesting)
      throw SceneError{source.at(xml), "elements nest deeper than " + std::to_string(max_nesting)};
    for (pugi::xml_node child : xml.children()) {
      if (child.type() != pugi::node_element) {
        check_text(child, source);
        continue;
      }
      parse_element(child, parent, source);
    }
    --_depth;
  }

  void parse_element(const pugi::xml_node &node, NodeDesc &parent, const SourceText &source) {
    std::string_view tag = node.name();
    SceneLocation loc = source.at(node);
    if (tag == "default") {
      check_attributes(node, source, {"name", "value"});
      std::string name = required(node, "name", source);
      if (!valid_parameter_name(name))
        throw SceneError{loc, "<default> name '" + name +
                                  "' is not letters, digits and '_' (not starting with a digit)"};
      std::string value = required(node, "value", source);
      _parameters.try_emplace(name, value);
      return;
    }
    if (tag == "include") {
      check_attributes(node, source, {"filename"});
      include(resolve(required(node, "filename", source), source, loc), parent, loc);
      return;
    }
    if (tag == "path") {
      check_attributes(node, source, {"value"});
      fs::path dir = required(node, "value", source);
      if (dir.is_relative())
        dir = source.directory / dir;
      std::error_code ec;
      if (!fs::is_directory(dir, ec))
        throw SceneError{loc, "<path> '" + dir.string() + "' is not a directory"};
      _search_paths->insert(_search_paths->begin(), dir.lexically_normal());
      return;
    }
    if (tag == "alias") {
      check_attributes(node, source, {"id", "as"});
      std::string id = required(node, "id", source), as = required(node, "as", source);
      auto it = _ids.find(id);
      if (it == _ids.end())
        throw SceneError{loc, "<alias> of unknown id '" + id + "'"};
      declare_id(as, it->second, loc);
      return;
    }
    if (tag == "ref") {
      check_attributes(node, source, {"id", "name"});
      Property p;
      p.name = node.attribute("name") ? property_name(node, source) : std::string{};
      p.reference = required(node, "id", source);
      p.value = std::shared_ptr<NodeDesc>{};
      p.location = loc;
      add_property(parent, std::move(p));
      _references.push_back({&parent, parent.properties.size() - 1});
      return;
    }
    if (tag == "spectrum" && !node.attribute("type")) {
      check_attributes(node, source, {"name", "value", "filename"});
      add_property(parent, {property_name(node, source), parse_spectrum(node, source), loc});
      return;
    }
    std::optional<NodeKind> kind = node_kind_of_tag(tag);
    if (kind && *kind != NodeKind::SCENE) {
      parse_object(node, *kind, parent, source);
      return;
    }
    Property p;
    p.location = loc;
    if (tag == "float") {
      check_attributes(node, source, {"name", "value"});
      p.name = property_name(node, source);
      p.value = parse_double(required(node, "value", source), loc, "float '" + p.name + "'");
    } else if (tag == "integer") {
      check_attributes(node, source, {"name", "value"});
      p.name = property_name(node, source);
      std::string text = required(node, "value", source);
      int64_t value = 0;
      std::string_view t = text;
      if (!t.empty() && t.front() == '+')
        t.remove_prefix(1);
      auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
      if (t.empty() || ec != std::errc{} || end != t.data() + t.size())
        throw SceneError{loc, "'" + text + "' is not an integer (integer '" + p.name + "')"};
      p.value = value;
    } else if (tag == "boolean") {
      check_attributes(node, source, {"name", "value"});
      p.name = property_name(node, source);
      std::string text = required(node, "value", source);
      std::string lower = text;
      std::transform(lower.begin(), lower.end(), lower.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      if (lower != "true" && lower != "false")
        throw SceneError{loc, "'" + text + "' is not 'true' or 'false' (boolean '" + p.name + "')"};
      p.value = lower == "true";
    } else if (tag == "string") {
      check_attributes(node, source, {"name", "value"});
      p.name = property_name(node, source);
      p.value = required(node, "value", source);
    } else if (tag == "rgb" || tag == "color") {
      check_attributes(node, source, {"name", "value"});
      p.name = property_name(node, source);
      std::vector<double> v = parse_list(required(node, "value", source), loc, "rgb");
      if (v.size() == 1)
        v = {v[0], v[0], v[0]};
      if (v.size() != 3)
        throw SceneError{loc, "<rgb> needs one or three numbers, got " + std::to_string(v.size())};
      p.value = RgbValue{{v[0], v[1], v[2]}};
    } else if (tag == "point" || tag == "vector") {
      check_attributes(node, source, {"name", "value", "x", "y", "z"});
      p.name = property_name(node, source);
      double3 v = parse_xyz(node, source, 0.0, tag);
      if (tag == "point")
        p.value = PointValue{v};
      else
        p.value = VectorValue{v};
    } else if (tag == "transform") {
      check_attributes(node, source, {"name"});
      p.name = property_name(node, source);
      p.value = parse_transform(node, source);
    } else {
      throw SceneError{loc, "unknown element <" + std::string(tag) +
                                ">; valid: the plugin kinds <bsdf>, <emitter>, <film>, "
                                "<integrator>, <medium>, <phase>, <rfilter>, <sampler>, "
                                "<sensor>, <shape>, <spectrum>, <texture>, <volume>, the "
                                "properties <boolean>, <float>, <integer>, <point>, <rgb>, "
                                "<spectrum>, <string>, <transform>, <vector>, and <alias>, "
                                "<default>, <include>, <path>, <ref>"};
    }
    add_property(parent, std::move(p));
  }

  void declare_id(const std::string &id, const std::shared_ptr<NodeDesc> &node,
                  const SceneLocation &loc) {
    auto [it, inserted] = _ids.emplace(id, node);
    if (!inserted)
      throw SceneError{loc, "id '" + id + "' is declared twice (first by the " +
                                it->second->describe() + " at " +
                                it->second->location.to_string() + ")"};
  }

  void parse_object(const pugi::xml_node &node, NodeKind kind, NodeDesc &parent,
                    const SourceText &source) {
    check_attributes(node, source, {"type", "id", "name"});
    auto desc = std::make_shared<NodeDesc>();
    desc->kind = kind;
    desc->location = source.at(node);
    desc->plugin = required(node, "type", source);
    desc->search_paths = _search_paths;
    if (std::optional<std::string> id = attribute(node, "id", source)) {
      if (id->empty())
        throw SceneError{desc->location, std::string("<") + node.name() + "> has an empty id"};
      desc->id = *id;
      declare_id(*id, desc, desc->location);
    }
    Property p;
    p.location = desc->location;
    if (node.attribute("name"))
      p.name = property_name(node, source);
    parse_children(node, *desc, source);
    p.value = desc;
    add_property(parent, std::move(p));
  }

  void include(const fs::path &file, NodeDesc &parent, const SceneLocation &loc) {
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(file, ec);
    if (std::find(_include_stack.begin(), _include_stack.end(), canonical) !=
        _include_stack.end()) {
      std::string chain;
      for (const fs::path &f : _include_stack)
        chain += f.filename().string() + " -> ";
      throw SceneError{loc, "cyclic include: " + chain + canonical.filename().string()};
    }
    if (_include_stack.size() > max_include_depth)
      throw SceneError{loc, "includes nest deeper than " + std::to_string(max_include_depth)};
    SourceText source{file.string(), file.parent_path(), read_file(file, loc)};
    _files.push_back(file.lexically_normal());
    _include_stack.push_back(canonical);
    pugi::xml_node root = load_document(source);
    bool upgrade = _upgrade;
    check_version(root, source);
    check_attributes(root, source, {"version"});
    parse_children(root, parent, source);
    _upgrade = upgrade;
    _include_stack.pop_back();
  }

  std::map<std::string, std::string> _parameters;
  std::set<std::string> _given, _used;
  std::map<std::string, std::shared_ptr<NodeDesc>> _ids;
  std::vector<ReferenceSite> _references;
  std::shared_ptr<std::vector<fs::path>> _search_paths;
  std::vector<fs::path> _include_stack;
  std::vector<fs::path> _files;
  std::vector<std::unique_ptr<pugi::xml_document>> _documents;
  bool _upgrade = false;
  size_t _depth = 0;
};

} // namespace

SceneDescription parse_mitsuba_xml(const fs::path &file, std::span<const SceneParameter> parameters) {
  return Parser{parameters}.parse_file(file);
}

SceneDescription parse_mitsuba_xml_string(std::string_view text, std::string_view name,
                                          const fs::path &directory,
                                          std::span<const SceneParameter> parameters) {
  return Parser{parameters}.parse_string(text, name, directory);
}

SpectrumValue load_spectrum_file(const fs::path &file) {
  std::ifstream in{file};
  if (!in)
    throw SceneError{{file.string(), 0}, "cannot read spectrum file '" + file.string() + "'"};
  SpectrumValue spectrum;
  std::string line;
  uint32_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    size_t hash = line.find('#');
    if (hash != std::string::npos)
      line.resize(hash);
    std::istringstream fields{line};
    std::string a, b, extra;
    if (!(fields >> a))
      continue;
    SceneLocation loc{file.string(), number};
    if (!(fields >> b) || (fields >> extra))
      throw SceneError{loc, "a spectrum file line is 'wavelength value'"};
    auto number_of = [&](const std::string &token) {
      char *end = nullptr;
      double v = std::strtod(token.c_str(), &end);
      if (end != token.c_str() + token.size() || !std::isfinite(v))
        throw SceneError{loc, "'" + token + "' is not a finite number"};
      return v;
    };
    double wavelength = number_of(a), value = number_of(b);
    if (!spectrum.wavelengths.empty() && wavelength <= spectrum.wavelengths.back())
      throw SceneError{loc, "wavelengths must increase"};
    spectrum.wavelengths.push_back(wavelength);
    spectrum.values.push_back(value);
  }
  if (spectrum.wavelengths.size() < 2)
    throw SceneError{{file.string(), number}, "a spectrum file needs at least two lines"};
  return spectrum;
}

} // namespace luisa::render
