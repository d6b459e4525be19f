//===- LuisaDialect.td - The luisa kernel dialect ----------*- tablegen -*-===//
//
// The dialect definition shared by the type, attribute and op files.
//
//===----------------------------------------------------------------------===//

#ifndef LUISA_IR_LUISADIALECT_TD
#define LUISA_IR_LUISADIALECT_TD

include "mlir/IR/OpBase.td"

def Luisa_Dialect : Dialect {
  let name = "luisa";
  let cppNamespace = "::luisa::ir";
  let summary = "Structured compute kernels recorded from the Luisa C++ DSL";
  let description = [{
    The `luisa` dialect is the kernel IR of the Luisa toolchain. It stays close
    to the C-like AST the embedded DSL records: kernels and callables hold
    structured statements (`luisa.if`, `luisa.loop`, `luisa.for`,
    `luisa.switch`) whose regions may leave early through `luisa.break`,
    `luisa.continue` and `luisa.return`; local variables are addressed through
    `!luisa.ref` values; resources (buffers, images, bindless arrays,
    acceleration structures) are function arguments only. Scalar and vector
    arithmetic reuses the upstream `arith`, `math` and `vector` dialects.
  }];
  let dependentDialects = [
    "::mlir::arith::ArithDialect",
    "::mlir::math::MathDialect",
    "::mlir::vector::VectorDialect"
  ];
  let useDefaultTypePrinterParser = 1;
  let useDefaultAttributePrinterParser = 1;
  let hasConstantMaterializer = 1;
  let hasRegionArgAttrVerify = 1;
  let extraClassDeclaration = [{
    void registerTypes();
    void registerAttributes();

    /// The name of the argument attribute that records how a kernel or
    /// callable uses a resource argument (see UsageAttr).
    static constexpr ::llvm::StringLiteral getUsageAttrName() {
      return ::llvm::StringLiteral("luisa.usage");
    }
  }];
}

class Luisa_Op<string mnemonic, list<Trait> traits = []>
    : Op<Luisa_Dialect, mnemonic, traits>;

#endif // LUISA_IR_LUISADIALECT_TD
