//===- luisa-render.cpp - render a Mitsuba 3 scene file -------------------===//
//
//   luisa-render SCENE.xml [-D name=value]... [--device cpu|opencl|vulkan]
//                [--spp N] [--resolution WxH] [--max-depth N] [--seed N]
//                [--light-sampler uniform|power] [-o FILE]... [--explain]
//
// Loads the scene (Mitsuba's conventions: -D sets a <default>, the scene's
// own values apply where no option overrides them), builds the device scene,
// compiles the kernel for it, renders, and writes each output (.exr: every
// channel as float; .png: the first three, tone-mapped sRGB). Errors in the
// scene are reported with file and line, and exit with status 1.
//
//===----------------------------------------------------------------------===//

#include <luisa/render/image_io.h>
#include <luisa/render/pipeline.h>
#include <luisa/runtime.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <sys/resource.h>
#include <unistd.h>
#include <vector>

using namespace luisa;
using namespace luisa::compute;
using namespace luisa::render;

namespace {

/// Parses "256", "320x240".
bool parse_resolution(const std::string &text, uint2 &resolution) {
  unsigned w = 0, h = 0;
  char x = 0, rest = 0;
  int n = std::sscanf(text.c_str(), "%u%c%u%c", &w, &x, &h, &rest);
  if (n == 1)
    h = w;
  else if (n != 3 || (x != 'x' && x != 'X'))
    return false;
  if (w == 0 || h == 0 || w > 16384 || h > 16384)
    return false;
  resolution = uint2{w, h};
  return true;
}

void draw_progress(uint32_t done, uint32_t total, double seconds) {
  constexpr int width = 40;
  int filled = int(double(done) / total * width);
  std::fprintf(stderr, "\r[%.*s%*s] %u/%u spp  %.1f s", filled,
               "========================================", width - filled, "", done, total,
               seconds);
  if (done == total)
    std::fputc('\n', stderr);
  std::fflush(stderr);
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

} // namespace

int main(int argc, char *argv[]) {
  CLI::App app{"Renders a Mitsuba 3 scene file with Luisa's renderer."};
  std::string scene_file, device_name, resolution_text, light_sampler = "uniform";
  std::vector<std::string> defines, outputs;
  RenderOptions options;
  uint32_t spp = 0, max_depth = 0, seed = 0;
  bool explain = false, quiet = false;
  app.add_option("scene", scene_file, "the scene file (Mitsuba 3 XML)")->required();
  app.add_option("-D", defines, "name=value: sets the scene parameter $name");
  app.add_option("--device", device_name,
                 "backend: cpu, opencl or vulkan (default: $LUISA_DEVICE, else cpu)");
  auto *spp_option = app.add_option("--spp", spp, "samples per pixel (overrides the sampler's)")
                         ->check(CLI::Range(1u, 1u << 24));
  auto *resolution_option =
      app.add_option("--resolution", resolution_text, "WxH, or one number for a square");
  auto *depth_option =
      app.add_option("--max-depth", max_depth,
                     "Mitsuba's max_depth: 1 emitters seen directly, 2 direct lighting, ...")
          ->check(CLI::Range(1u, 1u << 16));
  auto *seed_option = app.add_option("--seed", seed, "the sampler's seed");
  app.add_option("--light-sampler", light_sampler, "how next-event estimation picks a light")
      ->check(CLI::IsMember({"uniform", "power"}));
  app.add_option("--output,-o", outputs, "image files to write (.exr, .png)");
  app.add_flag("--explain", explain, "print what was built and compiled, and why");
  app.add_flag("--bounds-checks", options.bounds_checks,
               "check the kernel's buffer and image accesses (slower)");
  app.add_flag("--quiet,-q", quiet, "no progress bar");
  CLI11_PARSE(app, argc, argv);

  std::vector<SceneParameter> parameters;
  for (const std::string &d : defines) {
    size_t eq = d.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "luisa-render: -D %s: expected name=value\n", d.c_str());
      return 1;
    }
    parameters.emplace_back(d.substr(0, eq), d.substr(eq + 1));
  }
  if (*resolution_option) {
    uint2 resolution;
    if (!parse_resolution(resolution_text, resolution)) {
      std::fprintf(stderr, "luisa-render: --resolution: '%s' is not WxH or N (1 to 16384)\n",
                   resolution_text.c_str());
      return 1;
    }
    options.resolution = resolution;
  }
  if (*spp_option)
    options.spp = spp;
  if (*depth_option)
    options.max_depth = max_depth;
  if (*seed_option)
    options.seed = seed;
  options.light_sampler = light_sampler;
  if (outputs.empty())
    outputs = {std::filesystem::path(scene_file).stem().string() + ".exr"};
  for (const std::string &output : outputs) {
    std::string ext = std::filesystem::path(output).extension().string();
    if (ext != ".exr" && ext != ".png") {
      std::fprintf(stderr, "luisa-render: --output %s: unknown image format (use .exr or .png)\n",
                   output.c_str());
      return 1;
    }
  }
  try {
    std::unique_ptr<Scene> scene = Scene::load(scene_file, parameters);
    const SceneStatistics &stats = scene->statistics();
    Context context{argv[0]};
    Device device = context.create_device(device_name);
    Stream stream = device.create_stream();
    Pipeline pipeline{device, *scene, options};
    const Film *film = scene->camera()->film();
    uint32_t samples = scene->camera()->sampler()->sample_count();
    std::fprintf(stderr,
                 "luisa-render: %s on %s, %ux%u, %u spp; loaded in %.2f s (parse %.2f s, %zu "
                 "files, %zu triangles, %.1f MiB of meshes), device scene built in %.2f s "
                 "(%.1f MiB), kernel compiled in %.2f s\n",
                 scene->name().c_str(), std::string(device.backend_name()).c_str(),
                 film->crop_size().x, film->crop_size().y, samples,
                 stats.parse_seconds + stats.load_seconds, stats.parse_seconds, stats.files,
                 stats.triangles, stats.mesh_bytes / 1048576.0, pipeline.build_seconds(),
                 pipeline.device_bytes() / 1048576.0, pipeline.compile_seconds());
    for (const std::string &warning : pipeline.warnings())
      std::fprintf(stderr, "luisa-render: warning: %s\n", warning.c_str());
    if (explain)
      for (const std::string &line : pipeline.explanation())
        std::fprintf(stderr, "  %s\n", line.c_str());
    bool bar = !quiet && isatty(STDERR_FILENO);
    auto start = std::chrono::steady_clock::now();
    RenderResult result = pipeline.render(stream, [&](uint32_t done, uint32_t total) {
      if (bar)
        draw_progress(done, total,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                          .count());
    });
    double count = double(result.pixel_count()) * result.spp;
    std::fprintf(stderr,
                 "luisa-render: %.2f s, %.2f M samples/s, %llu non-finite samples dropped, "
                 "peak memory %.0f MiB\n",
                 result.seconds, count / result.seconds * 1e-6,
                 static_cast<unsigned long long>(result.nonfinite_samples), peak_rss_mib());
    for (const std::string &output : outputs) {
      if (std::filesystem::path(output).extension() == ".exr") {
        ImageData image;
        image.size = result.resolution;
        image.channels = result.channels;
        image.pixels = result.pixels;
        save_exr(output, image);
      } else {
        save_png(output, result.resolution, result.rgb());
      }
      std::fprintf(stderr, "luisa-render: wrote %s\n", output.c_str());
    }
  } catch (const SceneError &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "luisa-render: %s\n", e.what());
    return 1;
  }
  return 0;
}
