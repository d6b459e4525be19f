//===- SceneZTest.cpp - a scene file against its reference image ----------===//
//
//   luisa-scene-ztest SCENE [-D name=value]... [--device NAME]
//       [--reference REF.exr [--variance VAR.exr]]
//       [--mitsuba PYTHON --script mitsuba_reference.py --cache DIR]
//       [--material FRAGMENT.xml [--material-id ID]] [--two-sample]
//
// The Z-test harness of the renderer: renders SCENE (with Mitsuba's sample
// budget, 2e6 samples over the image) and compares it with a reference and
// its per-sample variance as Mitsuba's own render tests do (statistics.h:
// per-pixel z in XYZ, Šidák-corrected significance 0.01, 99.75 % of the pixel
// channels must pass), plus a test of the image mean per channel, and
// reports the power of both tests. The reference is the scene's own in
// Mitsuba's test layout (refs/<name>_ref_rgb.exr and _var.exr beside the
// scene), else one rendered by Mitsuba 3 (cached by scene and parameters),
// else the test is skipped.
//
// --material renders SCENE with the element of id ID (bsdf-matpreview, the
// preview object of Mitsuba's matpreview scene) replaced by the <bsdf> of
// FRAGMENT.xml: the derived scene is written under the cache directory, with
// <path> entries for the directories of SCENE and FRAGMENT, and both
// renderers load that file.
//
// --two-sample counts the reference's own noise (a Mitsuba reference of
// --reference-spp samples) and takes the larger of the two per-sample
// variances per pixel (statistics.h, two_sample_pixel_test): for scenes
// whose estimates are heavy-tailed (caustics seen through glass), where a
// few pixels of either image hold a rare bright path.
//
// Exit status: 0 passed, 1 failed, 77 skipped (a plugin the scene uses does
// not exist yet, or no reference can be had), with a line saying why.
//
//===----------------------------------------------------------------------===//

#include "support/statistics.h"

#include <luisa/render/image_io.h>
#include <luisa/render/pipeline.h>
#include <luisa/runtime.h>

#include <CLI/CLI.hpp>
#include <pugixml.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;
namespace fs = std::filesystem;

namespace {

constexpr int skipped = 77;

/// Whether a scene error means "not implemented yet" rather than "wrong".
bool is_missing_feature(const SceneError &e) {
  const std::string &m = e.message();
  return (m.starts_with("unknown ") && m.find(" plugin '") != std::string::npos) ||
         m.find("not implemented") != std::string::npos;
}

/// Mitsuba's layout: tests/scenes/<group>/<name>_<integrator>.xml has
/// refs/<name>_ref_rgb.exr and refs/<name>_ref_rgb_var.exr.
std::pair<fs::path, fs::path> own_reference(const fs::path &scene) {
  std::string stem = scene.stem().string();
  size_t underscore = stem.rfind('_');
  if (underscore == std::string::npos)
    return {};
  fs::path refs = scene.parent_path() / "refs";
  fs::path mean = refs / (stem.substr(0, underscore) + "_ref_rgb.exr");
  fs::path variance = refs / (stem.substr(0, underscore) + "_ref_rgb_var.exr");
  if (fs::exists(mean) && fs::exists(variance))
    return {mean, variance};
  return {};
}

std::string quote(const std::string &s) { return "'" + s + "'"; }

/// A key for the cached Mitsuba reference: the scene's XML files and the
/// parameters (FNV-1a).
std::string cache_key(const SceneDescription &description, const std::vector<std::string> &defines,
                      uint32_t spp) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](std::string_view s) {
    for (unsigned char c : s) {
      h ^= c;
      h *= 1099511628211ull;
    }
  };
  for (const fs::path &file : description.files) {
    std::ifstream in{file, std::ios::binary};
    std::stringstream text;
    text << in.rdbuf();
    mix(text.str());
  }
  for (const std::string &d : defines)
    mix(d);
  mix(std::to_string(spp));
  char s[32];
  std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h));
  return s;
}

/// SCENE with the element of id `id` replaced by FRAGMENT's <bsdf> (see the
/// file comment); returns the derived file's path, or throws with a message.
fs::path derive_scene(const fs::path &scene, const fs::path &fragment, const std::string &id,
                      const fs::path &directory) {
  auto load = [](pugi::xml_document &document, const fs::path &file) {
    pugi::xml_parse_result parsed = document.load_file(file.c_str());
    if (!parsed)
      throw std::runtime_error(file.string() + ": " + parsed.description() + " at byte " +
                               std::to_string(parsed.offset));
  };
  pugi::xml_document document, material;
  load(document, scene);
  load(material, fragment);
  pugi::xml_node bsdf = material.document_element();
  if (std::string_view{bsdf.name()} != "bsdf")
    throw std::runtime_error(fragment.string() + ": the root element must be a <bsdf>");
  pugi::xml_node target = document.find_node([&](const pugi::xml_node &node) {
    return node.attribute("id").value() == id;
  });
  if (!target)
    throw std::runtime_error(scene.string() + " has no element of id '" + id + "'");
  pugi::xml_node replacement = target.parent().insert_copy_before(bsdf, target);
  replacement.remove_attribute("id");
  replacement.append_attribute("id") = id.c_str();
  target.parent().remove_child(target);
  pugi::xml_node root = document.document_element();
  for (const fs::path &dir : {fs::weakly_canonical(fragment).parent_path(), fs::weakly_canonical(scene).parent_path()})
    root.prepend_child("path").append_attribute("value") = dir.c_str();
  fs::create_directories(directory);
  fs::path derived = directory / (scene.stem().string() + "-" + fragment.stem().string() + ".xml");
  // Tests running at once write their own files: the name holds the fragment.
  if (!document.save_file(derived.c_str(), "    "))
    throw std::runtime_error("cannot write " + derived.string());
  return derived;
}

} // namespace

int main(int argc, char *argv[]) {
  CLI::App app{"Compares a scene's render with its reference (Mitsuba's Z-test)."};
  std::string scene_file, device_name = "cpu", reference, variance, python, script, cache;
  std::vector<std::string> defines;
  double budget = 2e6;
  uint32_t reference_spp = 4096;
  app.add_option("scene", scene_file)->required();
  app.add_option("-D", defines, "name=value scene parameters");
  app.add_option("--device", device_name);
  app.add_option("--reference", reference, "reference mean (EXR)");
  app.add_option("--variance", variance, "reference per-sample variance (EXR)");
  app.add_option("--mitsuba", python, "a Python that can import mitsuba");
  app.add_option("--script", script, "mitsuba_reference.py");
  app.add_option("--cache", cache, "where Mitsuba references are kept");
  app.add_option("--budget", budget, "samples over the whole image (Mitsuba: 2e6)");
  app.add_option("--reference-spp", reference_spp, "samples per pixel of a Mitsuba reference");
  std::string material, material_id = "bsdf-matpreview";
  app.add_option("--material", material, "a <bsdf> to put in place of --material-id's element");
  app.add_option("--material-id", material_id, "the id of the element --material replaces");
  bool two_sample = false;
  app.add_flag("--two-sample", two_sample, "count the reference's noise too (heavy-tailed scenes)");
  bool render_reference = false;
  app.add_flag("--render-reference", render_reference,
               "render the reference with Mitsuba 3 even where the scene ships one");
  CLI11_PARSE(app, argc, argv);

  std::vector<SceneParameter> parameters;
  for (const std::string &d : defines) {
    size_t eq = d.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "-D %s: expected name=value\n", d.c_str());
      return 1;
    }
    parameters.emplace_back(d.substr(0, eq), d.substr(eq + 1));
  }
  if (!material.empty()) {
    if (cache.empty()) {
      std::fprintf(stderr, "--material needs --cache (where the derived scene is written)\n");
      return 1;
    }
    try {
      scene_file = derive_scene(scene_file, material, material_id, fs::path(cache) / "scenes").string();
    } catch (const std::exception &e) {
      std::printf("%s\n", e.what());
      return 1;
    }
  }
  std::unique_ptr<Scene> scene;
  try {
    scene = Scene::load(scene_file, parameters);
  } catch (const SceneError &e) {
    if (is_missing_feature(e)) {
      std::printf("SKIPPED: %s needs what is not implemented yet: %s\n", scene_file.c_str(), e.what());
      return skipped;
    }
    std::printf("%s\n", e.what());
    return 1;
  }
  const Film *film = scene->camera()->film();
  uint2 size = film->crop_size();
  uint32_t spp = static_cast<uint32_t>(std::max(1.0, budget / (double(size.x) * size.y)));

  // The reference.
  std::string origin;
  if (reference.empty() && !render_reference) {
    auto [mean, var] = own_reference(scene_file);
    if (!mean.empty()) {
      reference = mean.string();
      variance = var.string();
      origin = "Mitsuba's reference " + mean.filename().string();
    }
  }
  if (reference.empty()) {
    if (python.empty() || script.empty() || cache.empty() ||
        std::system((quote(python) + " -c 'import mitsuba' > /dev/null 2>&1").c_str()) != 0) {
      std::printf("SKIPPED: %s has no reference image and Mitsuba 3 is not available to render "
                  "one (scripts/mitsuba-venv.sh installs it from PyPI)\n",
                  scene_file.c_str());
      return skipped;
    }
    fs::create_directories(cache);
    fs::path file = fs::path(cache) / (fs::path(scene_file).stem().string() + "-" +
                                       cache_key(scene->description(), defines, reference_spp) +
                                       ".exr");
    if (!fs::exists(file)) {
      // Tests running at once may both render it: each writes its own file
      // and renames it into place (atomic).
      std::string tmp = file.string() + "." + std::to_string(::getpid()) + ".exr";
      std::string command = quote(python) + " " + quote(script) + " " + quote(scene_file) + " " +
                            quote(tmp) + " --spp " + std::to_string(reference_spp);
      for (const std::string &d : defines)
        command += " -D " + quote(d);
      command += " > " + quote(tmp + ".log") + " 2>&1";
      if (std::system(command.c_str()) != 0) {
        // A plugin Mitsuba 3 lacks (roughdiffuse is Mitsuba 0.6's) leaves
        // no reference to test against: skipped, saying so.
        std::ifstream log{tmp + ".log"};
        std::stringstream text;
        text << log.rdbuf();
        size_t missing = text.str().find("[PluginManager] Plugin \"");
        if (missing != std::string::npos) {
          std::string line = text.str().substr(missing, text.str().find('\n', missing) - missing);
          std::printf("SKIPPED: Mitsuba 3 cannot render a reference of %s: %s\n", scene_file.c_str(),
                      line.c_str());
          return skipped;
        }
        std::printf("Mitsuba could not render the reference; see %s.log\n", tmp.c_str());
        return 1;
      }
      fs::rename(tmp, file);
    }
    reference = file.string();
    origin = "a Mitsuba 3 reference at " + std::to_string(reference_spp) + " spp (" +
             file.filename().string() + ")";
  }

  try {
    test::ImageStats ref = test::load_stats(reference, variance, two_sample ? reference_spp : 0);
    if (ref.size.x != size.x || ref.size.y != size.y) {
      std::printf("the reference is %ux%u, the scene renders %ux%u\n", ref.size.x, ref.size.y,
                  size.x, size.y);
      return 1;
    }
    Context context{argv[0]};
    std::unique_ptr<Device> device_holder;
    try {
      device_holder = std::make_unique<Device>(context.create_device(device_name));
    } catch (const std::exception &e) {
      std::printf("SKIPPED: backend %s: %s\n", device_name.c_str(), e.what());
      return skipped;
    }
    Device &device = *device_holder;
    Stream stream = device.create_stream();
    RenderOptions options;
    options.spp = spp;
    options.moments = true;
    Pipeline pipeline{device, *scene, options};
    RenderResult result = pipeline.render(stream);
    test::ImageStats ours;
    ours.size = result.resolution;
    ours.spp = result.spp;
    ours.mean = result.rgb();
    ours.variance = result.rgb_variance();
    auto pixel_test = [two_sample](const test::ImageStats &a, const test::ImageStats &b) {
      return two_sample ? test::two_sample_pixel_test(a, b) : test::mitsuba_pixel_test(a, b);
    };
    test::PixelTest pixels = pixel_test(ours, ref);
    test::MeanTest means = test::image_mean_test(ours, ref);
    test::Power pixel_power = test::measure_power(ours, ref, [&](const auto &a, const auto &b) {
      return pixel_test(a, b).passed;
    });
    test::Power mean_power = test::measure_power(ours, ref, [](const auto &a, const auto &b) {
      return test::image_mean_test(a, b).passed;
    });
    std::printf("%s on %s: %ux%u, %u spp in %.2f s, against %s\n", scene_file.c_str(),
                device_name.c_str(), size.x, size.y, result.spp, result.seconds, origin.c_str());
    std::printf("  per-pixel test: %s\n    %s\n", pixels.summary().c_str(),
                pixel_power.summary().c_str());
    std::printf("  image mean test: %s\n    %s\n", means.summary().c_str(),
                mean_power.summary().c_str());
    std::printf("  non-finite samples: %llu\n",
                static_cast<unsigned long long>(result.nonfinite_samples));
    bool passed = pixels.passed && means.passed && result.nonfinite_samples == 0;
    std::printf("%s\n", passed ? "PASSED" : "FAILED");
    return passed ? 0 : 1;
  } catch (const std::exception &e) {
    std::printf("%s\n", e.what());
    return 1;
  }
}
