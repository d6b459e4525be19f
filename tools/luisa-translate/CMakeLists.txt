add_executable(luisa-translate luisa-translate.cpp)
target_link_libraries(luisa-translate PRIVATE
  LuisaCodegenCPU LuisaCodegenOpenCL LuisaIR luisa_compile_options MLIR)
