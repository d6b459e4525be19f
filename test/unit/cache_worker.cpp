//===- cache_worker.cpp - one process of the shared shader cache test -----===//
//
//   luisa-cache-worker <backend> <barrier-directory> <process-count>
//
// Waits until <process-count> workers have started (each leaves a file in
// the barrier directory), so that they compile at the same moment; then
// compiles and runs a kernel on the backend, checks its results and prints
// "loaded=<n> corrupted=<n>" (the backend's shader cache statistics). Exit
// codes: 0 success, 1 wrong results or an error, 77 the backend has no
// device here.
//
//===----------------------------------------------------------------------===//

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <unistd.h>

using namespace luisa;
using namespace luisa::compute;

int main(int argc, char **argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s <backend> <barrier-directory> <process-count>\n",
                 argv[0]);
    return 1;
  }
  std::string backend = argv[1];
  std::filesystem::path barrier = argv[2];
  size_t count = std::stoul(argv[3]);
  std::ofstream{barrier / ("ready-" + std::to_string(::getpid()))};
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    size_t ready = 0;
    for (const auto &entry : std::filesystem::directory_iterator(barrier))
      ready += entry.path().filename().string().starts_with("ready-");
    if (ready >= count)
      break;
    if (std::chrono::steady_clock::now() > deadline) {
      std::fprintf(stderr, "the other workers did not start\n");
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  try {
    Context context{argv[0]};
    Device device = [&] {
      try {
        return context.create_device(backend);
      } catch (const RuntimeError &e) {
        std::printf("no device: %s\n", e.what());
        std::exit(77);
      }
    }();
    Kernel1D kernel = [](BufferUInt data, UInt k) {
      UInt i = dispatch_id().x;
      UInt x = data.read(i);
      $for (j, 0u, 16u) { x = x * 747796405u + 2891336453u + k; };
      data.write(i, x);
    };
    auto shader = device.compile(kernel);
    Stream stream = device.create_stream();
    std::vector<uint32_t> values(1024), expected(1024);
    for (uint32_t i = 0; i < values.size(); ++i) {
      values[i] = i;
      uint32_t x = i;
      for (int j = 0; j < 16; ++j)
        x = x * 747796405u + 2891336453u + 3u;
      expected[i] = x;
    }
    Buffer<uint> buffer = device.create_buffer<uint>(values.size());
    stream << buffer.copy_from(values.data()) << shader(buffer, 3u).dispatch(1024)
           << buffer.copy_to(values.data()) << synchronize();
    if (values != expected) {
      std::fprintf(stderr, "wrong results\n");
      return 1;
    }
    uint64_t loaded = 0, corrupted = 0;
    for (const auto &[key, value] : device.impl()->statistics()) {
      if (key == "shader_cache.loaded")
        loaded = value;
      if (key == "shader_cache.corrupted")
        corrupted = value;
    }
    std::printf("loaded=%llu corrupted=%llu\n", (unsigned long long)loaded,
                (unsigned long long)corrupted);
    return 0;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
