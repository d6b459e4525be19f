# Passes over the luisa dialect.

set(LLVM_TABLEGEN_FLAGS -I ${CMAKE_CURRENT_SOURCE_DIR}/include)
include_directories(SYSTEM ${MLIR_INCLUDE_DIRS} ${LLVM_INCLUDE_DIRS})
add_subdirectory(include/luisa/passes)

add_library(LuisaPasses
  lib/ExpandMath.cpp
  lib/ResourceUsage.cpp
  lib/LoopPasses.cpp
  lib/ScopeNarrowing.cpp
  lib/Pipelines.cpp
  lib/Devirtualize.cpp
  lib/LowerRayQueries.cpp
  lib/LowerBindless.cpp
  lib/LibraryLinking.cpp
)
add_dependencies(LuisaPasses LuisaPassesIncGen)
target_include_directories(LuisaPasses PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(LuisaPasses
  PUBLIC LuisaIR
  PRIVATE luisa_compile_options)
