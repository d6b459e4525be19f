//===- mitsuba_xml.h - Mitsuba 3 scene files --------------------*- C++ -*-===//
//
// Reads a Mitsuba 3 XML scene (pugixml) into its description tree: the root
// is a NodeDesc of kind SCENE whose properties are the top-level plugins.
// Everything the format has is handled here: `version` (0.x scenes are
// upgraded as Mitsuba upgrades them: camelCase names become snake_case),
// `<default>` and `$name` substitution, `<include>` (cycles and depth are
// errors), `<path>`, ids and `<ref>` (to ids declared anywhere in the scene),
// `<alias>`, nested plugins, `<transform>` with translate / rotate / scale /
// matrix / lookat in any order, and the property tags `<rgb>`, `<spectrum>`
// (a value, `wavelength:value` lists, or a `.spd` file), `<float>`,
// `<integer>`, `<boolean>`, `<string>`, `<point>`, `<vector>`. Every error is
// a SceneError naming the file and line and, where there is a set of valid
// choices, listing them.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/scene_node.h"

#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace luisa::render {

/// `-D name=value` on the command line: overrides the scene's `<default>`.
using SceneParameter = std::pair<std::string, std::string>;

struct SceneDescription {
  std::shared_ptr<NodeDesc> root;
  /// Every file read (the scene and its includes), for hashing and messages.
  std::vector<std::filesystem::path> files;
};

/// Reads `file`. A parameter given but never substituted is an error, as in
/// Mitsuba (a misspelt -D would otherwise be silently ignored).
[[nodiscard]] SceneDescription parse_mitsuba_xml(const std::filesystem::path &file,
                                                 std::span<const SceneParameter> parameters = {});

/// Reads a scene from memory; `name` stands for the file in messages and
/// relative names resolve against `directory`.
[[nodiscard]] SceneDescription parse_mitsuba_xml_string(std::string_view text, std::string_view name,
                                                        const std::filesystem::path &directory,
                                                        std::span<const SceneParameter> parameters = {});

/// Reads a `.spd` spectrum file: lines of "wavelength value", `#` comments.
[[nodiscard]] SpectrumValue load_spectrum_file(const std::filesystem::path &file);

} // namespace luisa::render
