# LuisaRender: the renderer. For now the first-light path tracer of the
# Cornell box (docs/renderer.md).
find_package(OpenEXR 3 REQUIRED CONFIG)
find_library(LUISA_STB_LIBRARY stb REQUIRED)
find_path(LUISA_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

add_library(LuisaRender
  src/cornell_box.cpp
  src/image_io.cpp
  src/path_tracer.cpp)
target_include_directories(LuisaRender PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(LuisaRender PRIVATE ${LUISA_STB_INCLUDE_DIR})
target_link_libraries(LuisaRender
  PUBLIC LuisaDSL LuisaRuntime
  PRIVATE OpenEXR::OpenEXR ${LUISA_STB_LIBRARY} luisa_compile_options)
