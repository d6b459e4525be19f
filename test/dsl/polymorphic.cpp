// RUN: luisa-dsl-tests polymorphic | FileCheck %s --check-prefix=POLY
// RUN: luisa-dsl-tests single_implementation | FileCheck %s --check-prefix=SINGLE
// RUN: luisa-dsl-tests subset | FileCheck %s --check-prefix=SUBSET

#include "dsl_test.h"

using namespace luisa;
using namespace luisa::compute;

struct Material {
  virtual ~Material() = default;
  [[nodiscard]] virtual Expr<float3> eval(Expr<float3> wo) const = 0;
};

struct Lambert final : Material {
  float3 albedo;
  explicit Lambert(float3 a) : albedo{a} {}
  [[nodiscard]] Expr<float3> eval(Expr<float3> wo) const override {
    return albedo * (1.f / 3.14159265f) * wo.z;
  }
};

struct Mirror final : Material {
  [[nodiscard]] Expr<float3> eval(Expr<float3> wo) const override {
    return make_float3(-wo.x, -wo.y, wo.z);
  }
};

struct Emitter final : Material {
  float power;
  explicit Emitter(float p) : power{p} {}
  [[nodiscard]] Expr<float3> eval(Expr<float3>) const override {
    return make_float3(power);
  }
};

// POLY-LABEL: luisa.callable @shade
// POLY:         luisa.switch %{{.*}} : i32 interface "Material"
// POLY-NEXT:    case 0 {
// POLY:           arith.mulf
// POLY:         }
// POLY-NEXT:    case 1 {
// POLY:           arith.negf
// POLY:         }
// POLY-NEXT:    case 2 {
// POLY:         }
// POLY-NEXT:    default {
// POLY-NEXT:      luisa.unreachable
// POLY-NEXT:    }
LUISA_DSL_TEST(polymorphic) {
  Polymorphic<Material> materials{"Material"};
  uint lambert = materials.emplace<Lambert>(float3{0.5f, 0.5f, 0.5f});
  uint mirror = materials.emplace<Mirror>();
  uint emitter = materials.emplace<Emitter>(10.f);
  if (lambert != 0u || mirror != 1u || emitter != 2u)
    std::abort();
  Callable c{"shade", [&](UInt tag, Float3 wo) {
    Float3 result;
    materials.dispatch(tag, [&](const Material *m) { result = m->eval(wo); });
    return result;
  }};
  test::print(c);
}

// One implementation: no switch at all.
// SINGLE-LABEL: luisa.callable @single
// SINGLE-NOT:     luisa.switch
// SINGLE:         arith.mulf
// SINGLE:         luisa.return
LUISA_DSL_TEST(single_implementation) {
  Polymorphic<Material> materials{"Material"};
  materials.emplace<Lambert>(float3{0.5f, 0.5f, 0.5f});
  Callable c{"single", [&](UInt tag, Float3 wo) {
    Float3 result;
    materials.dispatch(tag, [&](const Material *m) { result = m->eval(wo); });
    return result;
  }};
  test::print(c);
}

// Dispatch over the tags a scene uses: the others are not compiled.
// SUBSET-LABEL: luisa.callable @subset
// SUBSET:         luisa.switch %{{.*}} : i32 interface "Material"
// SUBSET-NEXT:    case 0 {
// SUBSET:         case 2 {
// SUBSET-NOT:     case 1
// SUBSET:         default {
LUISA_DSL_TEST(subset) {
  Polymorphic<Material> materials{"Material"};
  materials.emplace<Lambert>(float3{0.5f, 0.5f, 0.5f});
  materials.emplace<Mirror>();
  materials.emplace<Emitter>(1.f);
  const uint32_t used[] = {0u, 2u};
  Callable c{"subset", [&](UInt tag, Float3 wo) {
    Float3 result;
    materials.dispatch(tag, used, [&](const Material *m) { result = m->eval(wo); });
    return result;
  }};
  test::print(c);
}
