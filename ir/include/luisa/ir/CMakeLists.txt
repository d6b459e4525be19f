set(LLVM_TARGET_DEFINITIONS LuisaOps.td)
mlir_tablegen(LuisaDialect.h.inc -gen-dialect-decls -dialect=luisa)
mlir_tablegen(LuisaDialect.cpp.inc -gen-dialect-defs -dialect=luisa)
mlir_tablegen(LuisaOps.h.inc -gen-op-decls)
mlir_tablegen(LuisaOps.cpp.inc -gen-op-defs)
mlir_tablegen(LuisaTypes.h.inc -gen-typedef-decls -typedefs-dialect=luisa)
mlir_tablegen(LuisaTypes.cpp.inc -gen-typedef-defs -typedefs-dialect=luisa)
mlir_tablegen(LuisaEnums.h.inc -gen-enum-decls)
mlir_tablegen(LuisaEnums.cpp.inc -gen-enum-defs)
mlir_tablegen(LuisaAttributes.h.inc -gen-attrdef-decls -attrdefs-dialect=luisa)
mlir_tablegen(LuisaAttributes.cpp.inc -gen-attrdef-defs -attrdefs-dialect=luisa)
add_public_tablegen_target(LuisaIRIncGen)

# The op, type and attribute reference of docs/ir.md is generated from the
# descriptions above; `make docs` copies it into docs/generated/.
mlir_tablegen(LuisaOps.md -gen-op-doc)
mlir_tablegen(LuisaTypes.md -gen-typedef-doc -typedefs-dialect=luisa)
mlir_tablegen(LuisaAttributes.md -gen-attrdef-doc -attrdefs-dialect=luisa)
add_public_tablegen_target(LuisaIRDocGen)
