#include <luisa/dsl/syntax.h>
#include <luisa/runtime.h>
#include <cstdio>
#include <vector>
using namespace luisa;
using namespace luisa::compute;
int main(int argc, char **argv) {
  Context context{argv[0]};
  Device device = context.create_device("cpu");
  Kernel1D scale = [](BufferFloat b, Float k) {
    UInt i = dispatch_id().x;
    b.write(i, b.read(i) * k);
  };
  auto shader = device.compile(scale);
  std::vector<float> host(1000);
  for (int i = 0; i < 1000; ++i) host[i] = float(i);
  auto buffer = device.create_buffer<float>(1000);
  Stream stream = device.create_stream();
  stream << buffer.copy_from(host.data()) << shader(buffer, 2.f).dispatch(1000) << buffer.copy_to(host.data()) << synchronize();
  std::printf("%g %g %g\n", host[0], host[1], host[999]);
  // bounds error
  try {
    stream << shader(buffer.view(0, 10), 2.f).dispatch(20) << synchronize();
  } catch (const RuntimeError &e) { std::printf("error: %s\n", e.what()); }
  try { stream << shader(buffer, 2.f).dispatch(0); } catch (const RuntimeError &e) { std::printf("error: %s\n", e.what()); }
  // barrier kernel
  Kernel1D rev = [](BufferFloat b) {
    Shared<float> tile{256};
    UInt t = thread_id().x;
    tile[t] = b.read(dispatch_id().x);
    barrier();
    b.write(dispatch_id().x, tile[255u - t]);
  };
  auto rs = device.compile(rev);
  stream << buffer.copy_from(host.data()) << rs(buffer).dispatch(512) << buffer.copy_to(host.data()) << synchronize();
  std::printf("%g %g %g\n", host[0], host[255], host[256]);
  return 0;
}
