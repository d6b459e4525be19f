// Misuse of the DSL is reported at record time with the file:line of the
// offending statement, and recording stops.
// RUN: not luisa-dsl-tests break_outside_loop | FileCheck %s --check-prefix=BREAK
// RUN: not luisa-dsl-tests continue_in_switch | FileCheck %s --check-prefix=CONTINUE
// RUN: not luisa-dsl-tests case_outside_switch | FileCheck %s --check-prefix=CASE
// RUN: not luisa-dsl-tests statement_between_cases | FileCheck %s --check-prefix=BETWEEN
// RUN: not luisa-dsl-tests duplicate_case | FileCheck %s --check-prefix=DUPLICATE
// RUN: not luisa-dsl-tests recursion | FileCheck %s --check-prefix=RECURSION
// RUN: not luisa-dsl-tests captured_value | FileCheck %s --check-prefix=CAPTURE
// RUN: not luisa-dsl-tests return_value_from_kernel | FileCheck %s --check-prefix=RETURN
// RUN: not luisa-dsl-tests outside_recording | FileCheck %s --check-prefix=OUTSIDE
// RUN: not luisa-dsl-tests stray_value_used_by_case | FileCheck %s --check-prefix=STRAY1
// RUN: not luisa-dsl-tests stray_value_used_after_switch | FileCheck %s --check-prefix=STRAY2
// RUN: not luisa-dsl-tests break_out_of_dispatch | FileCheck %s --check-prefix=DISPATCH1
// RUN: not luisa-dsl-tests break_out_of_single_dispatch | FileCheck %s --check-prefix=DISPATCH2
// RUN: not luisa-dsl-tests negative_unsigned_step | FileCheck %s --check-prefix=STEP

#include "dsl_test.h"

#include <optional>

using namespace luisa;
using namespace luisa::compute;

// BREAK: DslError: {{.*}}errors.cpp:[[@LINE+4]]: $break must be inside a $loop, $while, $for or $switch
LUISA_DSL_TEST(break_outside_loop) {
  Kernel1D k{[](Float x) {
    $if (x > 0.f) {
      $break;
    };
  }};
}

// CONTINUE: DslError: {{.*}}errors.cpp:[[@LINE+5]]: $continue must be inside a $loop, $while or $for
LUISA_DSL_TEST(continue_in_switch) {
  Kernel1D k{[](Int x) {
    $switch (x) {
      $case (1) {
        $continue;
      };
    };
  }};
}

// CASE: DslError: {{.*}}errors.cpp:[[@LINE+3]]: $case must be directly inside a $switch
LUISA_DSL_TEST(case_outside_switch) {
  Kernel1D k{[](Int x) {
    $case (1) {};
  }};
}

// BETWEEN: DslError: {{.*}}errors.cpp:[[@LINE+4]]: statements in a $switch must be inside a $case or $default
LUISA_DSL_TEST(statement_between_cases) {
  Callable c{[](Int x, Int &y) {
    $switch (x) {
      y = 1;
      $default {};
    };
  }};
}

// DUPLICATE: DslError: {{.*}}errors.cpp:[[@LINE+5]]: duplicate $case(3)
LUISA_DSL_TEST(duplicate_case) {
  Kernel1D k{[](Int x) {
    $switch (x) {
      $case (3) {};
      $case (3) {};
    };
  }};
}

// RECURSION: DslError: {{.*}}errors.cpp:[[@LINE+5]]: calling a callable that has no definition yet (recursion is not supported)
LUISA_DSL_TEST(recursion) {
  Callable<int(int)> factorial;
  factorial = Callable<int(int)>{[&](Int n) {
    $if (n > 1) {
      $return(n * factorial(n - 1));
    };
    $return(1);
  }};
}

// An operator cannot know its own line: the error names the last statement
// before it, here the kernel's definition (where compilers differ on the line
// of a multi-line initializer).
// CAPTURE: DslError: {{.*}}errors.cpp:{{[0-9]+}}: a value of another kernel or callable is used in @kernel_{{[0-9]+}}; pass it as an argument instead of capturing it
LUISA_DSL_TEST(captured_value) {
  std::optional<Expr<float>> leaked;
  Callable c{[&](Float x) {
    leaked.emplace(x * 2.f);
    return x;
  }};
  Kernel1D k{[&](Float y) {
    Float z = *leaked + y;
  }};
}

// RETURN: DslError: {{.*}}errors.cpp:[[@LINE+3]]: @kernel_{{[0-9]+}} returns nothing, but $return has a value
LUISA_DSL_TEST(return_value_from_kernel) {
  Kernel1D k{[](Float x) {
    $return(x);
  }};
}

// OUTSIDE: DslError: a DSL value was used outside of a kernel or callable definition
LUISA_DSL_TEST(outside_recording) { Float x = 1.f; }

// Values recorded in a $switch body outside its cases are errors even when
// a case or later code uses them (and tearing down never crashes).
// STRAY1: DslError: {{.*}}errors.cpp:[[@LINE+4]]: statements in a $switch must be inside a $case or $default
LUISA_DSL_TEST(stray_value_used_by_case) {
  Kernel1D k{[](BufferFloat b, UInt t) {
    $switch (t) {
      auto stray = b.read(0u) + 1.f;
      $case (0) {
        b.write(0u, stray);
      };
    };
  }};
}

// STRAY2: DslError: {{.*}}errors.cpp:[[@LINE+5]]: statements in a $switch must be inside a $case or $default
LUISA_DSL_TEST(stray_value_used_after_switch) {
  Kernel1D k{[](BufferFloat b, UInt t) {
    std::optional<Expr<float>> v;
    $switch (t) {
      v.emplace(b.read(0u) * 3.f);
      $default {};
    };
    b.write(1u, *v);
  }};
}

struct Shape {
  virtual ~Shape() = default;
  virtual void visit(Expr<uint> i) const = 0;
};
struct Sphere final : Shape {
  void visit(Expr<uint> i) const override {
    $if (i > 3u) {
      $break;
    };
  }
};
struct Box final : Shape {
  void visit(Expr<uint>) const override {}
};

// $break cannot leave a dispatch: with several implementations it would
// only leave the hidden switch.
// DISPATCH1: DslError: {{.*}}errors.cpp:{{[0-9]+}}: $break cannot leave a Polymorphic<Shape>::dispatch
LUISA_DSL_TEST(break_out_of_dispatch) {
  Polymorphic<Shape> shapes{"Shape"};
  shapes.emplace<Sphere>();
  shapes.emplace<Box>();
  Kernel1D k{[&](UInt tag) {
    $for (i, 10u) {
      shapes.dispatch(tag, [&](const Shape *s) { s->visit(i); });
    };
  }};
}

// The same with a single implementation, where no switch is recorded.
// DISPATCH2: DslError: {{.*}}errors.cpp:{{[0-9]+}}: $break cannot leave a Polymorphic<Shape>::dispatch
LUISA_DSL_TEST(break_out_of_single_dispatch) {
  Polymorphic<Shape> shapes{"Shape"};
  shapes.emplace<Sphere>();
  Kernel1D k{[&](UInt tag) {
    $for (i, 10u) {
      shapes.dispatch(tag, [&](const Shape *s) { s->visit(i); });
    };
  }};
}

// STEP: DslError: {{.*}}errors.cpp:[[@LINE+3]]: a negative step for an unsigned $for never ends the way it reads; use signed bounds
LUISA_DSL_TEST(negative_unsigned_step) {
  Kernel1D k{[](UInt n, BufferUInt b) {
    $for (i, n, 0u, -1) {
      b.write(i, i);
    };
  }};
}
