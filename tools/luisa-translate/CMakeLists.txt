add_executable(luisa-translate luisa-translate.cpp)
target_link_libraries(luisa-translate PRIVATE
  LuisaCodegenCPU LuisaCodegenOpenCL LuisaCodegenSpirv LuisaIR luisa_compile_options MLIR)
