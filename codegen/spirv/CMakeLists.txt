# The SPIR-V code generator: luisa dialect -> SPIR-V for Vulkan compute,
# built with glslang's spv::Builder and validated by SPIRV-Tools.
find_package(Threads REQUIRED)
find_package(glslang CONFIG REQUIRED)
find_package(SPIRV-Tools CONFIG REQUIRED)
find_package(SPIRV-Tools-opt CONFIG REQUIRED)
add_library(LuisaCodegenSpirv
  lib/SpirvCodegen.cpp
)
target_include_directories(LuisaCodegenSpirv PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The bounds-check record is the OpenCL generator's (luisa/codegen/opencl/ABI.h).
target_include_directories(LuisaCodegenSpirv PUBLIC
  ${PROJECT_SOURCE_DIR}/codegen/opencl/include)
target_link_libraries(LuisaCodegenSpirv
  PUBLIC LuisaIR LuisaPasses
  PRIVATE glslang::SPIRV SPIRV-Tools-opt SPIRV-Tools-static luisa_compile_options)
