# The embedded C++ DSL. Its public headers are MLIR-free; only the recorder
# (src/function_builder.cpp) links the IR.
add_library(LuisaDSL src/function_builder.cpp)
target_include_directories(LuisaDSL PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(LuisaDSL
  PUBLIC LuisaCore LuisaRuntimeCore
  PRIVATE LuisaIR luisa_compile_options)
