//===- render_support.h - what the renderer's tests share ------*- C++ -*-===//
#pragma once

#include "statistics.h"

#include <luisa/render/pipeline.h>
#include <luisa/runtime.h>

#include <functional>
#include <memory>
#include <string>

namespace luisa::render::test {

/// The cpu device, created once.
[[nodiscard]] compute::Device &cpu();
/// Every installed backend that can create a device here (cpu first);
/// the others are printed as "SKIPPED: backend ..." lines.
[[nodiscard]] std::vector<compute::Device *> devices();

/// The bundled scenes (renderer/scenes).
[[nodiscard]] std::string bundled_scene(const std::string &name);
/// `../shared/data/mitsuba`, or empty where it is absent.
[[nodiscard]] std::string shared_data();

/// Renders a scene on `device` with moments (per-sample variance).
[[nodiscard]] RenderResult render_scene(compute::Device &device, Scene &scene, RenderOptions options = {});
/// The first three channels and their variance as ImageStats.
[[nodiscard]] ImageStats stats_of(const RenderResult &result);
/// A scene from XML text (relative files resolve in the bundled scenes).
[[nodiscard]] std::unique_ptr<Scene> scene_from(const std::string &xml,
                                                std::span<const SceneParameter> parameters = {});

} // namespace luisa::render::test
