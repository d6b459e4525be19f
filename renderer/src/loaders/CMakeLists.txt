# LuisaRenderMeshIO: the mesh readers (OBJ, PLY, Mitsuba .serialized) the
# shape plugins use; see renderer/include/luisa/render/loaders/mesh_loaders.h.
# It needs the runtime's headers (compute::Triangle) but not its library.
find_package(tinyobjloader REQUIRED CONFIG)
find_package(ZLIB REQUIRED)

add_library(LuisaRenderMeshIO STATIC
  mesh_data.cpp
  obj.cpp
  ply.cpp
  serialized.cpp)
target_include_directories(LuisaRenderMeshIO PUBLIC
  ${PROJECT_SOURCE_DIR}/renderer/include
  ${PROJECT_SOURCE_DIR}/runtime/include)
target_link_libraries(LuisaRenderMeshIO
  PUBLIC LuisaCore
  PRIVATE tinyobjloader::tinyobjloader ZLIB::ZLIB luisa_compile_options)
