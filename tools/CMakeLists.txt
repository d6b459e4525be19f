add_subdirectory(luisa-opt)
