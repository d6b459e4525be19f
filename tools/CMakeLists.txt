add_subdirectory(luisa-opt)
add_subdirectory(luisa-translate)
add_subdirectory(luisa-render)
add_subdirectory(luisa-opencl-build)
