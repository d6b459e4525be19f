// The LuisaRender paper's Listing 4: a callable that encodes sRGB and a 2D
// kernel that writes a gradient to an image. Recording needs no device; the
// program prints the kernel's IR, which luisa-opt reads:
//
//   build/bin/luisa-example-gradient > gradient.lir
//   build/bin/luisa-opt gradient.lir --canonicalize

#include <luisa/dsl/syntax.h>

#include <iostream>

using namespace luisa;
using namespace luisa::compute;

int main() {
  Callable to_srgb = [](Float3 x) {
    $if (all(x <= 0.00031308f)) {
      x = 12.92f * x;
    } $else {
      x = 1.055f * pow(x, 1.f / 2.4f) - .055f;
    };
    return x;
  };
  Kernel2D fill = [&](ImageFloat image) {
    auto coord = dispatch_id().xy();
    auto size = make_float2(dispatch_size().xy());
    auto rg = make_float2(coord) / size;
    // invoke the callable
    auto srgb = to_srgb(make_float3(rg, 1.f));
    image.write(coord, make_float4(srgb, 1.f));
  };
  std::cout << fill.dump();
}
