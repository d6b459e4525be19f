find_package(CLI11 CONFIG REQUIRED)
add_executable(luisa-render luisa-render.cpp)
target_link_libraries(luisa-render PRIVATE LuisaRender CLI11::CLI11 luisa_compile_options)
