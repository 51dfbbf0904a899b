# The meltsim command: thin, only wires the modules together.
add_executable(meltsim main.cpp cmd_geometry.cpp cmd_check.cpp cmd_materials.cpp cmd_run.cpp cmd_render.cpp cmd_report.cpp cmd_study.cpp)
target_link_libraries(meltsim PRIVATE meltsim::studies meltsim::postprocess meltsim::solver CLI11::CLI11)
target_compile_definitions(meltsim PRIVATE MELTSIM_VERSION="${PROJECT_VERSION}")
install(TARGETS meltsim)
set_target_properties(meltsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
