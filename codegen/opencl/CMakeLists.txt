# The OpenCL code generator: luisa dialect -> OpenCL C 1.2 source.
add_library(LuisaCodegenOpenCL
  lib/OpenCLCodegen.cpp
)
target_include_directories(LuisaCodegenOpenCL PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaCodegenOpenCL
  PUBLIC LuisaIR LuisaPasses
  PRIVATE luisa_compile_options)
