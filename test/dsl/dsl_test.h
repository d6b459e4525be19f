//===- dsl_test.h - FileCheck tests of recorded DSL programs ----*- C++ -*-===//
//
// Each test/dsl/*.cpp file is both a lit test and part of the
// luisa-dsl-tests program: LUISA_DSL_TEST(name) registers a function that
// records kernels and prints their IR, and the file's RUN line runs it
// through FileCheck against the CHECK lines next to the DSL code.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <luisa/dsl/syntax.h>

#include <functional>
#include <iostream>
#include <map>
#include <string>

namespace luisa::test {

std::map<std::string, std::function<void()>> &dsl_tests();

struct DslTestRegistrar {
  DslTestRegistrar(const char *name, std::function<void()> body) {
    dsl_tests().emplace(name, std::move(body));
  }
};

/// Prints the IR of a kernel or callable for FileCheck.
template <typename F>
void print(const F &function, bool locations = false) {
  std::cout << function.dump(locations) << std::endl;
}

} // namespace luisa::test

#define LUISA_DSL_TEST(name)                                                   \
  static void luisa_dsl_test_##name();                                         \
  static ::luisa::test::DslTestRegistrar luisa_dsl_registrar_##name{           \
      #name, luisa_dsl_test_##name};                                           \
  static void luisa_dsl_test_##name()
