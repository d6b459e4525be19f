//===- ior.h - indices of refraction by name or by number ------*- C++ -*-===//
//
// Mitsuba's IOR parameters: a dielectric's `int_ior` / `ext_ior` is a number
// or one of the names of Mitsuba's include/mitsuba/render/ior.h; a
// conductor's complex IOR is `eta` and `k` (colours, spectra, textures) or a
// `material` whose measured spectra (Mitsuba's data/ior/<name>.eta.spd and
// .k.spd) are read at load time and converted to linear sRGB as Mitsuba's
// RGB variants convert them (ior_from_file: CIE 1931 without D65, negative
// channels clamped to zero).
//
// The spectra are not part of the project: they are looked up in
// $LUISA_IOR_DIR, else in ../shared/data/mitsuba/ior beside the source tree.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene.h"
#include "luisa/render/base/texture.h"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace luisa::render {

/// Mitsuba's named IORs (vacuum, helium, hydrogen, air, carbon dioxide, water,
/// acetone, ethanol, carbon tetrachloride, glycerol, benzene, silicone oil,
/// bromine, water ice, fused quartz, pyrex, acrylic glass, polypropylene,
/// bk7, sodium chloride, amber, pet, diamond); case-insensitive as in Mitsuba.
[[nodiscard]] std::optional<double> named_ior(std::string_view name);

/// A dielectric IOR property that may be a float or a name; `fallback_name`
/// where absent; errors list the names.
[[nodiscard]] double load_ior(const Properties &props, std::string_view name,
                              std::string_view fallback_name);

struct ConductorIor {
  const Texture *eta;
  const Texture *k;
};

/// A conductor's eta and k: `material` = "none" (eta 0, k 1) or a named
/// metal, or `eta` and `k` (colours, spectra, textures).
[[nodiscard]] ConductorIor load_conductor_ior(SceneLoader &loader, const Properties &props);

/// Mitsuba's conductor material names (the measured spectra it ships), and
/// "none".
[[nodiscard]] const std::vector<std::string_view> &conductor_material_names();

/// The directories searched for `<material>.eta.spd`: $LUISA_IOR_DIR where it
/// is set, else ../shared/data/mitsuba/ior beside the source tree.
[[nodiscard]] std::vector<std::filesystem::path> ior_data_directories();

/// The linear sRGB eta and k of a named conductor material, from its measured
/// spectra; a SceneError (at `location`) naming the material, the places
/// looked and the valid names where they cannot be read.
struct ConductorColors {
  double3 eta;
  double3 k;
};
[[nodiscard]] ConductorColors conductor_ior_colors(std::string_view material,
                                                   const SceneLocation &location = {});

} // namespace luisa::render
