//===- SceneFuzzer.cpp - libFuzzer target for reading scene files ---------===//
//
// Feeds arbitrary bytes to the Mitsuba XML reader and the plugins it
// creates, as `luisa-render` reads a scene file: every input must end in a
// scene or a SceneError (a message with a file and line), never in a crash,
// a hang or another exception. Relative file names resolve in an empty
// directory, so the fuzzer exercises the reader and the plugins' parameter
// checks rather than the file system.
//
// Run it with `make fuzz` (scripts/fuzz.sh); see docs/testing.md.
//
//===----------------------------------------------------------------------===//

#include <luisa/render/base/scene.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  static const std::filesystem::path empty = [] {
    std::filesystem::path dir = std::filesystem::temp_directory_path() / "luisa-scene-fuzzer";
    std::filesystem::create_directories(dir);
    return dir;
  }();
  std::string_view text{reinterpret_cast<const char *>(data), size};
  try {
    std::unique_ptr<luisa::render::Scene> scene =
        luisa::render::Scene::load_string(text, "fuzz.xml", empty);
  } catch (const luisa::render::SceneError &e) {
    // The promise: a located message.
    if (std::string_view(e.what()).find(": error: ") == std::string_view::npos)
      std::abort();
  }
  // Any other exception escapes and libFuzzer reports it as a crash.
  return 0;
}
