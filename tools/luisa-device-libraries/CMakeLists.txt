# Records the DSL device libraries at build time
# (runtime/backends/common/device_libraries.cpp embeds its output).
add_executable(luisa-device-libraries
  main.cpp
  accel_traversal.cpp
  bindless_library.cpp
  device_library.cpp
)
target_include_directories(luisa-device-libraries PRIVATE
  ${PROJECT_SOURCE_DIR}/runtime/backends/common)
target_link_libraries(luisa-device-libraries PRIVATE
  LuisaDSL LuisaIR luisa_compile_options)
