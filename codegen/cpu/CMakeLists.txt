# The CPU code generator: luisa dialect -> LLVM dialect -> LLVM IR.
add_library(LuisaCodegenCPU
  lib/ConvertLuisaToLLVM.cpp
  lib/CpuCodegen.cpp
)
target_include_directories(LuisaCodegenCPU PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaCodegenCPU
  PUBLIC LuisaIR LuisaPasses
  PRIVATE luisa_compile_options)
