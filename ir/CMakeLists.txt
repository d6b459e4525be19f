# The luisa MLIR dialect: types, attributes, ops, verifiers, memory layout.

# TableGen reads the .td files relative to these include paths.
set(LLVM_TABLEGEN_FLAGS -I ${CMAKE_CURRENT_SOURCE_DIR}/include)
include_directories(SYSTEM ${MLIR_INCLUDE_DIRS} ${LLVM_INCLUDE_DIRS})
add_subdirectory(include/luisa/ir)

add_library(LuisaIR
  lib/Layout.cpp
  lib/LuisaAttributes.cpp
  lib/LuisaDialect.cpp
  lib/LuisaOps.cpp
  lib/LuisaTypes.cpp
  lib/ModuleIO.cpp
  lib/FunctionVerifier.cpp
)
add_dependencies(LuisaIR LuisaIRIncGen LuisaIRDocGen)
target_include_directories(LuisaIR PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(LuisaIR
  PUBLIC luisa_mlir_headers MLIR LLVM
  PRIVATE luisa_compile_options)
