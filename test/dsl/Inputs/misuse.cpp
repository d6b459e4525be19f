// Misuses of the DSL that must not compile; misuse.test compiles this file
// once per CASE and expects an error on the line of that case. CASE 0
// compiles, which proves that the other errors come from the misuse alone.
#include <luisa/dsl/syntax.h>
using namespace luisa;
using namespace luisa::compute;
struct Incomplete { float a; int b; float c; };
struct Hidden { float a; char tag; float3 b; float c; };
void record() {
  Callable c = [](Float3 a, Float2 b, Float3 v, Int i, Float f) {
#if CASE == 0
    auto ok = a + v * f + make_float3(b, f);
#elif CASE == 1
    auto mixed_sizes = a + b;
#elif CASE == 2
    (a + v) = v;
#elif CASE == 3
    v.xy() = b;
#elif CASE == 4
    auto mixed_elements = v * i;
#elif CASE == 5
    auto float_modulo = f % f;
#elif CASE == 6
    Kernel1D k = [](Float x) {};
    k(f);
#elif CASE == 7
    Kernel1D k = [](Float &x) {};
#elif CASE == 10
    $for (j, i, cast<uint>(i)) {};
#endif
  };
}
#if CASE == 8
LUISA_STRUCT(Incomplete, a, c) {};
#elif CASE == 9
LUISA_STRUCT(Hidden, a, b, c) {};
#endif
