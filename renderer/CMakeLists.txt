# LuisaRender: the renderer (docs/renderer.md). A plugin scene graph read from
# Mitsuba 3 scene files, the device scene, and integrators written in the DSL.
#
# The plugins register themselves at static initialization; nothing refers
# to them by name, so LuisaRender links the plugin library whole (a plain
# static library would drop every plugin).
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(pugixml REQUIRED CONFIG)
# OpenImageIO reads the textures' images. Its CMake package refers to the
# command-line tools of openimageio-tools, which the library does not need:
# find the library itself.
find_library(LUISA_OIIO_LIBRARY OpenImageIO REQUIRED)
find_library(LUISA_OIIO_UTIL_LIBRARY OpenImageIO_Util REQUIRED)
find_path(LUISA_OIIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(LUISA_STB_LIBRARY stb REQUIRED)
find_path(LUISA_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

add_subdirectory(src/loaders)

# One plugin a file under a folder per plugin kind: adding a plugin is adding
# its file (CONFIGURE_DEPENDS re-globs when files come or go).
set(LUISA_RENDER_SOURCE_FOLDERS base cameras films filters integrators light_samplers lights
    materials samplers shapes spectra textures)
set(LUISA_RENDER_SOURCES src/image_io.cpp src/loaders/mitsuba_xml.cpp)
foreach(folder ${LUISA_RENDER_SOURCE_FOLDERS})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${folder}/*.cpp)
  list(APPEND LUISA_RENDER_SOURCES ${sources})
endforeach()
add_library(LuisaRenderPlugins STATIC ${LUISA_RENDER_SOURCES})
target_include_directories(LuisaRenderPlugins PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(LuisaRenderPlugins PRIVATE ${LUISA_STB_INCLUDE_DIR} ${LUISA_OIIO_INCLUDE_DIR})
set_source_files_properties(src/materials/ior.cpp PROPERTIES COMPILE_DEFINITIONS LUISA_SOURCE_DIR="${LUISA_SOURCE_DIR}") # ../shared/data/mitsuba/ior
target_link_libraries(LuisaRenderPlugins
  PUBLIC LuisaDSL LuisaRuntime LuisaRenderMeshIO
  PRIVATE OpenEXR::OpenEXR ${LUISA_OIIO_LIBRARY} ${LUISA_OIIO_UTIL_LIBRARY} pugixml::pugixml ${LUISA_STB_LIBRARY}
          luisa_compile_options)

add_library(LuisaRender INTERFACE)
target_link_libraries(LuisaRender INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,LuisaRenderPlugins>")
