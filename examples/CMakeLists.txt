add_executable(luisa-example-gradient gradient.cpp)
target_link_libraries(luisa-example-gradient PRIVATE LuisaDSL luisa_compile_options)
add_executable(luisa-example-scale scale.cpp)
target_link_libraries(luisa-example-scale PRIVATE LuisaDSL LuisaRuntime luisa_compile_options)
