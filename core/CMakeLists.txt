# Host basic types and the MLIR-free description of kernel types, shared by
# the runtime, the DSL and the renderer.
add_library(LuisaCore src/type.cpp)
target_include_directories(LuisaCore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaCore PRIVATE luisa_compile_options)
