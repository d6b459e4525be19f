//===- render_support.cpp - what the renderer's tests share ----------------===//

#include "render_support.h"

#include <cstdio>
#include <filesystem>

namespace luisa::render::test {

using namespace luisa::compute;

namespace {
Context &context() {
  static Context c;
  return c;
}
} // namespace

Device &cpu() {
  static Device device = context().create_device("cpu");
  return device;
}

std::vector<Device *> devices() {
  static std::vector<std::unique_ptr<Device>> others;
  static bool probed = false;
  if (!probed) {
    probed = true;
    for (const std::string &backend : Context::installed_backends()) {
      if (backend == "cpu")
        continue;
      try {
        others.push_back(std::make_unique<Device>(context().create_device(backend)));
      } catch (const std::exception &e) {
        std::printf("SKIPPED: backend %s: %s\n", backend.c_str(), e.what());
      }
    }
  }
  std::vector<Device *> all{&cpu()};
  for (auto &d : others)
    all.push_back(d.get());
  return all;
}

std::string bundled_scene(const std::string &name) {
  return std::string(LUISA_SOURCE_DIR) + "/renderer/scenes/" + name;
}

std::string shared_data() {
  std::string dir = std::string(LUISA_SOURCE_DIR) + "/../shared/data/mitsuba";
  return std::filesystem::is_directory(dir) ? dir : std::string{};
}

RenderResult render_scene(Device &device, Scene &scene, RenderOptions options) {
  options.moments = true;
  Pipeline pipeline{device, scene, options};
  Stream stream = device.create_stream();
  return pipeline.render(stream);
}

ImageStats stats_of(const RenderResult &result) {
  ImageStats s;
  s.size = result.resolution;
  s.spp = result.spp;
  s.mean = result.rgb();
  s.variance = result.rgb_variance();
  return s;
}

std::unique_ptr<Scene> scene_from(const std::string &xml, std::span<const SceneParameter> parameters) {
  return Scene::load_string(xml, "test.xml", std::string(LUISA_SOURCE_DIR) + "/renderer/scenes",
                            parameters);
}

} // namespace luisa::render::test
