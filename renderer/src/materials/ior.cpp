//===- ior.cpp - indices of refraction by name or by number -----------------===//

#include "ior.h"

#include "luisa/render/base/spectrum.h"
#include "luisa/render/loaders/mitsuba_xml.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <system_error>

namespace luisa::render {

namespace {

struct NamedIor {
  std::string_view name;
  double value;
};

/// Mitsuba's include/mitsuba/render/ior.h (Hecht, Optics, 4th edition; 0-20
/// degrees Celsius at about 589 nm), in its order.
constexpr std::array<NamedIor, 23> ior_table{{
    {"vacuum", 1.0},
    {"helium", 1.000036},
    {"hydrogen", 1.000132},
    {"air", 1.000277},
    {"carbon dioxide", 1.00045},
    {"water", 1.3330},
    {"acetone", 1.36},
    {"ethanol", 1.361},
    {"carbon tetrachloride", 1.461},
    {"glycerol", 1.4729},
    {"benzene", 1.501},
    {"silicone oil", 1.52045},
    {"bromine", 1.661},
    {"water ice", 1.31},
    {"fused quartz", 1.458},
    {"pyrex", 1.470},
    {"acrylic glass", 1.49},
    {"polypropylene", 1.49},
    {"bk7", 1.5046},
    {"sodium chloride", 1.544},
    {"amber", 1.55},
    {"pet", 1.5750},
    {"diamond", 2.419},
}};

/// The materials of Mitsuba's data/ior (its conductor documentation lists
/// them; the "-e" entries are the extraordinary rays of birefringent ones).
constexpr std::array<std::string_view, 72> conductor_names{
    "none",      "a-C",        "Ag",        "Al",         "AlAs",      "AlAs_palik",
    "AlSb",      "AlSb_palik", "Au",        "Be",         "Be_palik",  "Cr",
    "CsI",       "CsI_palik",  "Cu",        "Cu_palik",   "Cu2O",      "Cu2O_palik",
    "CuO",       "CuO_palik",  "d-C",       "d-C_palik",  "Hg",        "Hg_palik",
    "HgTe",      "HgTe_palik", "Ir",        "Ir_palik",   "K",         "K_palik",
    "Li",        "Li_palik",   "MgO",       "MgO_palik",  "Mo",        "Mo_palik",
    "Na_palik",  "Nb",         "Nb_palik",  "Ni_palik",   "Rh",        "Rh_palik",
    "Se",        "Se_palik",   "Se-e",      "Se-e_palik", "SiC",       "SiC_palik",
    "SnTe",      "SnTe_palik", "Ta",        "Ta_palik",   "Te",        "Te_palik",
    "Te-e",      "Te-e_palik", "ThF4",      "ThF4_palik", "TiC",       "TiC_palik",
    "TiN",       "TiN_palik",  "TiO2",      "TiO2_palik", "TiO2-e",    "TiO2-e_palik",
    "VC",        "VC_palik",   "V_palik",   "VN",         "VN_palik",  "W",
};

std::string lower(std::string_view s) {
  std::string out{s};
  for (char &c : out)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string ior_names() {
  std::string list;
  for (const NamedIor &e : ior_table)
    list += (list.empty() ? "" : ", ") + std::string(e.name);
  return list;
}

std::string conductor_name_list() {
  std::string list;
  for (std::string_view n : conductor_material_names())
    list += (list.empty() ? "" : ", ") + std::string(n);
  return list;
}

/// Mitsuba's ior_from_file in RGB mode: spectrum_list_to_srgb(..., bounded =
/// false, d65 = false), which clamps negative channels to zero.
double3 ior_spectrum_to_srgb(const SpectrumValue &spectrum) {
  double3 rgb = xyz_to_linear_srgb(spectrum_to_xyz(spectrum, /*d65=*/false));
  for (int i = 0; i < 3; ++i)
    rgb[i] = std::max(rgb[i], 0.0);
  return rgb;
}

float3 as_float3(double3 v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}

} // namespace

std::optional<double> named_ior(std::string_view name) {
  std::string key = lower(name);
  for (const NamedIor &e : ior_table)
    if (e.name == key)
      return e.value;
  return std::nullopt;
}

double load_ior(const Properties &props, std::string_view name, std::string_view fallback_name) {
  double value = 0.0;
  if (props.has(name) && props.type(name) != PropertyType::STRING) {
    value = props.get_float(name); // a number (a wrong type is get_float's error)
  } else {
    std::string ior = props.get_string(name, fallback_name);
    std::optional<double> v = named_ior(ior);
    if (!v)
      props.error(name, "property '" + std::string(name) + "' of " + props.desc().describe() +
                            ": no IOR is named '" + ior +
                            "'; give a number or one of: " + ior_names());
    value = *v;
  }
  if (!(value > 0.0) || !std::isfinite(value))
    props.error(name, "property '" + std::string(name) + "' of " + props.desc().describe() +
                          " must be a positive index of refraction, not " + std::to_string(value));
  return value;
}

const std::vector<std::string_view> &conductor_material_names() {
  static const std::vector<std::string_view> names{conductor_names.begin(),
                                                   conductor_names.end()};
  return names;
}

std::vector<std::filesystem::path> ior_data_directories() {
  // $LUISA_IOR_DIR replaces the default (so that it can also point away from it).
  if (const char *env = std::getenv("LUISA_IOR_DIR"); env && *env)
    return {std::filesystem::path{env}};
  std::vector<std::filesystem::path> dirs;
#ifdef LUISA_SOURCE_DIR
  dirs.push_back(std::filesystem::path{LUISA_SOURCE_DIR} / ".." / "shared" / "data" / "mitsuba" /
                 "ior");
#endif
  return dirs;
}

ConductorColors conductor_ior_colors(std::string_view material, const SceneLocation &location) {
  std::string name{material};
  std::vector<std::filesystem::path> dirs = ior_data_directories();
  for (const std::filesystem::path &dir : dirs) {
    std::filesystem::path eta = dir / (name + ".eta.spd"), k = dir / (name + ".k.spd");
    std::error_code ec;
    if (std::filesystem::is_regular_file(eta, ec) && std::filesystem::is_regular_file(k, ec))
      return {ior_spectrum_to_srgb(load_spectrum_file(eta)),
              ior_spectrum_to_srgb(load_spectrum_file(k))};
  }
  const auto &names = conductor_material_names();
  bool known = std::find(names.begin(), names.end(), material) != names.end();
  std::string places;
  for (const std::filesystem::path &dir : dirs)
    places += (places.empty() ? "'" : ", '") + dir.lexically_normal().string() + "'";
  if (places.empty())
    places = "nowhere (LUISA_IOR_DIR is not set and the build names no source directory)";
  std::string message =
      known ? "the measured IOR of conductor material '" + name + "' (" + name + ".eta.spd and " +
                  name + ".k.spd, Mitsuba's data/ior) is not in " + places +
                  "; set LUISA_IOR_DIR to a directory holding them"
            : "no conductor material is named '" + name + "' (looked for " + name +
                  ".eta.spd in " + places + ")";
  throw SceneError{location, message + "; valid names: " + conductor_name_list()};
}

ConductorIor load_conductor_ior(SceneLoader &loader, const Properties &props) {
  bool has_eta = props.has("eta"), has_k = props.has("k");
  std::string material = props.get_string("material", "none");
  if (material != "none" && (has_eta || has_k))
    props.error("material", "give either 'material' or 'eta' and 'k', not both");
  if (material == "none" || has_eta) {
    // Mitsuba's defaults: eta 0, k 1, which reflects everything.
    return {loader.load_texture(props, "eta", float3{0.f, 0.f, 0.f}, SpectrumUsage::UNBOUNDED),
            loader.load_texture(props, "k", float3{1.f, 1.f, 1.f}, SpectrumUsage::UNBOUNDED)};
  }
  ConductorColors c = conductor_ior_colors(material, props.location("material"));
  // Absent properties with the measured values as their defaults: constants
  // owned by the loader like any other.
  return {loader.load_texture(props, "eta", as_float3(c.eta), SpectrumUsage::UNBOUNDED),
          loader.load_texture(props, "k", as_float3(c.k), SpectrumUsage::UNBOUNDED)};
}

} // namespace luisa::render
