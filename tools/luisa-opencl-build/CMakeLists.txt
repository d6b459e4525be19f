# luisa-opencl-build: builds OpenCL C with the real OpenCL compiler (for the
# lit tests of the OpenCL code generator). Only with an OpenCL ICD.
find_package(OpenCL)
if(OpenCL_FOUND)
  add_executable(luisa-opencl-build luisa-opencl-build.cpp)
  target_compile_definitions(luisa-opencl-build PRIVATE CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(luisa-opencl-build PRIVATE OpenCL::OpenCL luisa_compile_options)
endif()
