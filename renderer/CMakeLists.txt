# LuisaRender: the renderer (docs/renderer.md). A plugin scene graph read from
# Mitsuba 3 scene files, the device scene, and integrators written in the DSL.
#
# The plugins register themselves at static initialization; nothing refers
# to them by name, so LuisaRender links the plugin library whole (a plain
# static library would drop every plugin).
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(pugixml REQUIRED CONFIG)
find_library(LUISA_STB_LIBRARY stb REQUIRED)
find_path(LUISA_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

add_subdirectory(src/loaders)

add_library(LuisaRenderPlugins STATIC
  src/base/geometry.cpp
  src/base/interaction.cpp
  src/base/light_sampler.cpp
  src/base/pipeline.cpp
  src/base/plugins.cpp
  src/base/scene.cpp
  src/base/scene_node.cpp
  src/base/transform.cpp
  src/base/warp.cpp
  src/cameras/orthographic.cpp
  src/cameras/perspective.cpp
  src/cameras/projective.cpp
  src/cameras/thinlens.cpp
  src/films/hdrfilm.cpp
  src/filters/box.cpp
  src/filters/gaussian.cpp
  src/filters/lanczos.cpp
  src/filters/mitchell.cpp
  src/filters/tent.cpp
  src/image_io.cpp
  src/integrators/aov.cpp
  src/integrators/direct.cpp
  src/integrators/moment.cpp
  src/integrators/monte_carlo.cpp
  src/integrators/path.cpp
  src/lights/area.cpp
  src/lights/point.cpp
  src/loaders/mitsuba_xml.cpp
  src/materials/conductor.cpp
  src/materials/diffuse.cpp
  src/materials/twosided.cpp
  src/samplers/independent.cpp
  src/samplers/ldsampler.cpp
  src/samplers/multijitter.cpp
  src/samplers/pcg.cpp
  src/samplers/stratified.cpp
  src/shapes/analytic_shape.cpp
  src/shapes/cube.cpp
  src/shapes/cylinder.cpp
  src/shapes/disk.cpp
  src/shapes/instance.cpp
  src/shapes/mesh_shape.cpp
  src/shapes/obj.cpp
  src/shapes/ply.cpp
  src/shapes/rectangle.cpp
  src/shapes/serialized.cpp
  src/shapes/shapegroup.cpp
  src/shapes/sphere.cpp
  src/spectra/spectrum.cpp
  src/textures/bitmap.cpp
  src/textures/checkerboard.cpp)
target_include_directories(LuisaRenderPlugins PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(LuisaRenderPlugins PRIVATE ${LUISA_STB_INCLUDE_DIR})
target_link_libraries(LuisaRenderPlugins
  PUBLIC LuisaDSL LuisaRuntime LuisaRenderMeshIO
  PRIVATE OpenEXR::OpenEXR pugixml::pugixml ${LUISA_STB_LIBRARY} luisa_compile_options)

add_library(LuisaRender INTERFACE)
target_link_libraries(LuisaRender INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,LuisaRenderPlugins>")
