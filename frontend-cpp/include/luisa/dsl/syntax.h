//===- syntax.h - everything a kernel author includes -----------*- C++ -*-===//
//
// #include <luisa/dsl/syntax.h> and `using namespace luisa::compute;`.
// No MLIR header is reachable from here (test/dsl/header-hygiene.test).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/dsl/builtin.h"
#include "luisa/dsl/expr.h"
#include "luisa/dsl/func.h"
#include "luisa/dsl/polymorphic.h"
#include "luisa/dsl/resource.h"
#include "luisa/dsl/bindless.h"
#include "luisa/dsl/rtx.h"
#include "luisa/dsl/stmt.h"
#include "luisa/dsl/struct.h"
