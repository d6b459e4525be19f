//===- error.h - run-time errors --------------------------------*- C++ -*-===//
//
// Every error the runtime reports is a RuntimeError whose message names what
// went wrong: the resource, the kernel, the argument and, for errors found
// while a kernel ran, the DSL source location.
//
//===----------------------------------------------------------------------===//

#pragma once

#include <stdexcept>
#include <string>

namespace luisa::compute {

class RuntimeError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

} // namespace luisa::compute
