//===- luisa-opt.cpp - the luisa IR optimizer driver ----------------------===//
//
// MlirOptMain over the luisa dialect, the upstream dialects its kernels use
// and the generic MLIR passes. Reads .lir text or .lirb bytecode (detected by
// the bytecode magic), writes text or, with --emit-bytecode, bytecode.
//
//===----------------------------------------------------------------------===//

#include "luisa/ir/LuisaDialect.h"

#include "mlir/IR/DialectRegistry.h"
#include "mlir/Tools/mlir-opt/MlirOptMain.h"
#include "mlir/Transforms/Passes.h"

int main(int argc, char **argv) {
  mlir::registerTransformsPasses();
  mlir::DialectRegistry registry;
  luisa::ir::registerLuisaDialects(registry);
  return mlir::asMainReturnCode(mlir::MlirOptMain(
      argc, argv, "Luisa kernel IR optimizer driver\n", registry));
}
