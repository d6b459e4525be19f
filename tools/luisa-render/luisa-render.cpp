//===- luisa-render.cpp - render the bundled Cornell box ------------------===//
//
//   luisa-render [--device cpu|opencl|vulkan] [--spp N] [--resolution WxH]
//                [--max-depth N] [--filter box|gaussian] [--scene NAME]
//                [--output FILE]... [--explain]
//
// Renders the first-light scene (the Cornell box) with the megakernel path
// tracer and writes each --output (.exr: float, .png: tone-mapped sRGB).
// Scene files come with the full renderer (DESIGN.md §8).
//
//===----------------------------------------------------------------------===//

#include <luisa/render/image_io.h>
#include <luisa/render/path_tracer.h>
#include <luisa/runtime.h>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>
#include <unistd.h>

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
               "========================================", width - filled, "",
               done, total, seconds);
  if (done == total)
    std::fputc('\n', stderr);
  std::fflush(stderr);
}

} // namespace

int main(int argc, char *argv[]) {
  CLI::App app{"Renders the bundled Cornell box with Luisa's path tracer."};
  std::string device_name, scene_name = "cornell-box", resolution_text = "256x256",
                           filter = "box";
  RenderOptions options;
  std::vector<std::string> outputs;
  bool explain = false, quiet = false;
  app.add_option("--device", device_name,
                 "backend: cpu, opencl or vulkan (default: $LUISA_DEVICE, else cpu)");
  app.add_option("--scene", scene_name, "cornell-box or cornell-box-mirror")
      ->check(CLI::IsMember({"cornell-box", "cornell-box-mirror"}));
  app.add_option("--spp", options.spp, "samples per pixel")->check(CLI::Range(1u, 1u << 20));
  app.add_option("--resolution", resolution_text, "WxH, or one number for a square");
  app.add_option("--max-depth", options.max_depth,
                 "most surface interactions per path (1: direct lighting)")
      ->check(CLI::Range(1u, 1024u));
  app.add_option("--filter", filter, "pixel filter")
      ->check(CLI::IsMember({"box", "gaussian"}));
  app.add_option("--seed", options.seed, "random seed");
  app.add_option("--output,-o", outputs, "image files to write (.exr, .png)");
  app.add_flag("--explain", explain, "print what the kernel was specialized to");
  app.add_flag("--bounds-checks", options.bounds_checks,
               "check the kernel's buffer and image accesses (slower)");
  app.add_flag("--quiet,-q", quiet, "no progress bar");
  CLI11_PARSE(app, argc, argv);
  if (!parse_resolution(resolution_text, options.resolution)) {
    std::fprintf(stderr, "luisa-render: --resolution: '%s' is not WxH or N "
                         "(1 to 16384)\n", resolution_text.c_str());
    return 1;
  }
  options.filter = filter == "box" ? PixelFilter::BOX : PixelFilter::GAUSSIAN;
  if (outputs.empty())
    outputs = {scene_name + ".exr", scene_name + ".png"};
  for (const std::string &output : outputs) {
    std::string ext = std::filesystem::path(output).extension().string();
    if (ext != ".exr" && ext != ".png") {
      std::fprintf(stderr, "luisa-render: --output %s: unknown image format (use "
                           ".exr or .png)\n", output.c_str());
      return 1;
    }
  }
  try {
    Context context{argv[0]};
    Device device = context.create_device(device_name);
    Stream stream = device.create_stream();
    Scene scene = cornell_box(scene_name == "cornell-box-mirror");
    PathTracer tracer{device, scene, options};
    std::fprintf(stderr, "luisa-render: %s on %s, %ux%u, %u spp, max depth %u "
                         "(kernel compiled in %.2f s)\n",
                 scene.name.c_str(), std::string(device.backend_name()).c_str(),
                 options.resolution.x, options.resolution.y, options.spp,
                 options.max_depth, tracer.compile_seconds());
    if (explain)
      for (const std::string &line : tracer.explanation())
        std::fprintf(stderr, "  %s\n", line.c_str());
    bool bar = !quiet && isatty(STDERR_FILENO);
    auto start = std::chrono::steady_clock::now();
    RenderResult result = tracer.render(stream, [&](uint32_t done, uint32_t total) {
      if (bar)
        draw_progress(done, total,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                    start).count());
    });
    double samples = double(options.resolution.x) * options.resolution.y * options.spp;
    std::fprintf(stderr, "luisa-render: %.2f s, %.2f M samples/s, %llu non-finite "
                         "samples dropped\n",
                 result.seconds, samples / result.seconds * 1e-6,
                 static_cast<unsigned long long>(result.nonfinite_samples));
    for (const std::string &output : outputs) {
      save_image(output, result.resolution, result.mean);
      std::fprintf(stderr, "luisa-render: wrote %s\n", output.c_str());
    }
  } catch (const std::exception &e) {
    std::fprintf(stderr, "luisa-render: %s\n", e.what());
    return 1;
  }
  return 0;
}
