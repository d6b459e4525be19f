# The runtime: the device interface, resources, commands and streams
# (LuisaRuntimeCore, no LLVM/MLIR), the backends, and LuisaRuntime, which
# links the backends that were built and lists them in Context.

add_library(LuisaRuntimeCore
  src/command.cpp
  src/shader.cpp
  src/stream.cpp
)
target_include_directories(LuisaRuntimeCore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaRuntimeCore
  PUBLIC LuisaCore
  PRIVATE luisa_compile_options)

find_package(TBB REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED COMPONENTS context CONFIG)

add_library(LuisaBackendCPU
  backends/cpu/cpu_compiler.cpp
  backends/cpu/cpu_device.cpp
  backends/cpu/cpu_kernel_runtime.cpp
)
target_link_libraries(LuisaBackendCPU
  PUBLIC LuisaRuntimeCore
  PRIVATE LuisaCodegenCPU LuisaIR TBB::tbb Boost::context luisa_compile_options)

add_library(LuisaRuntime src/context.cpp)
target_compile_definitions(LuisaRuntime PRIVATE LUISA_BACKEND_CPU)
target_link_libraries(LuisaRuntime
  PUBLIC LuisaRuntimeCore LuisaBackendCPU
  PRIVATE luisa_compile_options)
