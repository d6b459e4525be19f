add_executable(luisa-opt luisa-opt.cpp)
target_link_libraries(luisa-opt PRIVATE LuisaCodegenCPU LuisaPasses LuisaIR luisa_compile_options MLIR)
