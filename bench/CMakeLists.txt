# Benchmarks: not tests. Each prints ratios against a baseline measured in the same run.
add_executable(bench_geometry bench_geometry.cpp)
target_link_libraries(bench_geometry PRIVATE meltsim::geometry)

add_executable(bench_dem bench_dem.cpp liggghts_reference.cpp process.cpp)
target_link_libraries(bench_dem PRIVATE meltsim::solver)

add_executable(bench_dam_break bench_dam_break.cpp interfoam_reference.cpp process.cpp)
target_link_libraries(bench_dam_break PRIVATE meltsim::solver)
add_executable(bench_fluid_modes bench_fluid_modes.cpp)
target_link_libraries(bench_fluid_modes PRIVATE meltsim::solver)
target_compile_definitions(bench_fluid_modes PRIVATE MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(bench_work_precision bench_work_precision.cpp)
target_link_libraries(bench_work_precision PRIVATE meltsim::solver meltsim::postprocess)
target_compile_definitions(bench_work_precision PRIVATE MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(bench_skipping bench_skipping.cpp)
target_link_libraries(bench_skipping PRIVATE meltsim::solver)
target_compile_definitions(bench_skipping PRIVATE MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
