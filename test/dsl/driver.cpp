//===- driver.cpp - runs one registered DSL test by name ------------------===//

#include "dsl_test.h"

#include <cstdlib>

std::map<std::string, std::function<void()>> &luisa::test::dsl_tests() {
  static std::map<std::string, std::function<void()>> tests;
  return tests;
}

int main(int argc, char **argv) {
  auto &tests = luisa::test::dsl_tests();
  if (argc != 2 || !tests.contains(argv[1])) {
    std::cerr << "usage: luisa-dsl-tests <test>; tests:";
    for (auto &[name, _] : tests)
      std::cerr << " " << name;
    std::cerr << "\n";
    return 2;
  }
  try {
    tests.at(argv[1])();
  } catch (const luisa::compute::DslError &error) {
    std::cout << "DslError: " << error.what() << std::endl;
    return 1;
  }
  return 0;
}
