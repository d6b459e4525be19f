// Record a kernel, compile it for a device and run it: the runtime's
// quick start. The device is the one LUISA_DEVICE names (default: cpu).
//
//   build/bin/luisa-example-scale [backend]

#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>

#include <cstdio>
#include <numeric>
#include <vector>

using namespace luisa;
using namespace luisa::compute;

int main(int argc, char *argv[]) {
  Context context{argv[0]};
  Device device = context.create_device(argc > 1 ? argv[1] : "");
  Stream stream = device.create_stream();

  Kernel1D scale = [](BufferFloat buffer, Float k) {
    UInt i = dispatch_id().x;
    buffer.write(i, buffer.read(i) * k);
  };
  // Each block of 256 threads reverses its part of the buffer through
  // shared memory.
  Kernel1D reverse = [](BufferFloat buffer) {
    Shared<float> tile{256};
    UInt t = thread_id().x;
    tile[t] = buffer.read(dispatch_id().x);
    barrier();
    buffer.write(dispatch_id().x, tile[255u - t]);
  };
  auto scale_shader = device.compile(scale);
  auto reverse_shader = device.compile(reverse);

  std::vector<float> host(1024);
  std::iota(host.begin(), host.end(), 0.f);
  Buffer<float> buffer = device.create_buffer<float>(host.size());
  stream << buffer.copy_from(host.data())
         << scale_shader(buffer, 2.f).dispatch(1024)
         << reverse_shader(buffer).dispatch(1024)
         << buffer.copy_to(host.data()) << synchronize();
  std::printf("%s: %g %g %g %g\n", std::string(device.backend_name()).c_str(),
              host[0], host[255], host[256], host[1023]);
}
