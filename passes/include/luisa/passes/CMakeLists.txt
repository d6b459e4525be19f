set(LLVM_TARGET_DEFINITIONS Passes.td)
mlir_tablegen(Passes.h.inc -gen-pass-decls -name Luisa)
add_public_tablegen_target(LuisaPassesIncGen)
