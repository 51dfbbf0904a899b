# libFuzzer targets (configure with -DMELTSIM_FUZZ=ON and clang; scripts/fuzz does it all).
# Every file of the fuzz build is compiled with -fsanitize=fuzzer-no-link,address,undefined (top
# CMakeLists); the targets link libFuzzer's main. Only the gmsh- and CGAL-free core is built.
foreach(target fuzz_scene fuzz_stl)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${target} PRIVATE MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_link_libraries(fuzz_scene PRIVATE meltsim::scene)
target_link_libraries(fuzz_stl PRIVATE meltsim::geometry_core)

# The seed corpora and dictionaries, written at run time from the examples and the bad-input battery.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE meltsim::geometry_core nlohmann_json::nlohmann_json)
target_compile_definitions(fuzz_seeds PRIVATE MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
