//===- device_library.h - callables recorded in the DSL for kernels -*- C++ -*-===//
//
// The device libraries that lowering passes link into kernels (the ray
// traversal, the bindless heap access) are DSL callables recorded once per
// process: recorded through a kernel that calls them, then renamed to the
// fixed symbols the passes look for, the kernel dropped.
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/runtime/rhi/device_interface.h"

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace luisa::compute::backend {

/// MLIR bytecode of `module` (a kernel's, holding the callables it calls)
/// with the callables `renames` names (recorded symbol, fixed symbol)
/// renamed and the kernel removed.
[[nodiscard]] std::string
library_bytecode(const ShaderModule &module,
                 const std::vector<std::pair<std::string_view, std::string_view>> &renames);

} // namespace luisa::compute::backend
