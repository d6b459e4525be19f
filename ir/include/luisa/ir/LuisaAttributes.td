//===- LuisaAttributes.td - luisa enums and attributes -----*- tablegen -*-===//

#ifndef LUISA_IR_LUISAATTRIBUTES_TD
#define LUISA_IR_LUISAATTRIBUTES_TD

include "luisa/ir/LuisaDialect.td"
include "mlir/IR/AttrTypeBase.td"
include "mlir/IR/EnumAttr.td"

//===----------------------------------------------------------------------===//
// Enums
//===----------------------------------------------------------------------===//

def Luisa_PixelKind : I32EnumAttr<"PixelKind",
    "the scalar kind a kernel reads from and writes to an image", [
      I32EnumAttrCase<"Float", 0, "f32">,
      I32EnumAttrCase<"Int", 1, "i32">,
      I32EnumAttrCase<"UInt", 2, "u32">
    ]> {
  let cppNamespace = "::luisa::ir";
  let genSpecializedAttr = 0;
}

def Luisa_AddressSpace : I32EnumAttr<"AddressSpace",
    "the memory a reference points into", [
      I32EnumAttrCase<"Private", 0, "private">,
      I32EnumAttrCase<"Shared", 1, "shared">
    ]> {
  let cppNamespace = "::luisa::ir";
  let genSpecializedAttr = 0;
}

def Luisa_AtomicKind : I32EnumAttr<"AtomicKind",
    "read-modify-write operation of luisa.atomic", [
      I32EnumAttrCase<"Exchange", 0, "exchange">,
      I32EnumAttrCase<"Add", 1, "add">,
      I32EnumAttrCase<"Sub", 2, "sub">,
      I32EnumAttrCase<"And", 3, "and">,
      I32EnumAttrCase<"Or", 4, "or">,
      I32EnumAttrCase<"Xor", 5, "xor">,
      I32EnumAttrCase<"Min", 6, "min">,
      I32EnumAttrCase<"Max", 7, "max">,
      I32EnumAttrCase<"UMin", 8, "umin">,
      I32EnumAttrCase<"UMax", 9, "umax">
    ]> {
  let cppNamespace = "::luisa::ir";
}

def Luisa_Usage : I32EnumAttr<"Usage",
    "how a function uses a resource argument", [
      I32EnumAttrCase<"None", 0, "none">,
      I32EnumAttrCase<"Read", 1, "read">,
      I32EnumAttrCase<"Write", 2, "write">,
      I32EnumAttrCase<"ReadWrite", 3, "read_write">
    ]> {
  let cppNamespace = "::luisa::ir";
  let genSpecializedAttr = 0;
}

//===----------------------------------------------------------------------===//
// Attributes
//===----------------------------------------------------------------------===//

def Luisa_UsageAttr : EnumAttr<Luisa_Dialect, Luisa_Usage, "usage"> {
  let summary = "how a kernel or callable uses one of its resource arguments";
  let description = [{
    Attached by the usage analysis to resource arguments as the argument
    attribute `luisa.usage`; the runtime's command scheduler reads it to build
    each dispatch's read and write sets.

    ```mlir
    luisa.kernel @copy(%src: !luisa.buffer<f32> {luisa.usage = #luisa.usage<read>},
                       %dst: !luisa.buffer<f32> {luisa.usage = #luisa.usage<write>})
    ```
  }];
  let assemblyFormat = "`<` $value `>`";
}

#endif // LUISA_IR_LUISAATTRIBUTES_TD
