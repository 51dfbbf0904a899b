meltsim_add_test(NAME verification_apparatus_geometry LABEL verification WHOLE
  SOURCES test_apparatus_geometry.cpp
  LIBS meltsim::geometry)
meltsim_add_test(NAME verification_surface_query LABEL verification
  SOURCES test_surface_query.cpp
  LIBS meltsim::geometry OpenMP::OpenMP_CXX)
meltsim_add_test(NAME verification_geometry_command LABEL verification WHOLE
  SOURCES test_geometry_command.cpp
  LIBS meltsim::geometry nlohmann_json::nlohmann_json)
meltsim_add_test(NAME verification_dem_contacts LABEL verification
  SOURCES test_dem_contacts.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_dem_scenes LABEL verification
  SOURCES test_dem_scenes.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_extruder_geometry LABEL verification
  SOURCES test_extruder_geometry.cpp
  LIBS meltsim::geometry)
meltsim_add_test(NAME verification_run_command LABEL verification
  SOURCES test_run_command.cpp
  LIBS nlohmann_json::nlohmann_json)
meltsim_add_test(NAME verification_shell_model LABEL verification
  SOURCES test_shell_model.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_heat_contacts LABEL verification
  SOURCES test_heat_contacts.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_fluid_coupling LABEL verification
  SOURCES test_fluid_coupling.cpp
  LIBS meltsim::solver nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
target_include_directories(verification_fluid_coupling PRIVATE ${HDF5_C_INCLUDE_DIRS})
meltsim_add_test(NAME verification_fluid_flow LABEL verification
  SOURCES test_fluid_flow.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_dam_break LABEL slow
  SOURCES test_dam_break.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME verification_flow_coupling LABEL verification
  SOURCES test_flow_coupling.cpp
  LIBS meltsim::solver nlohmann_json::nlohmann_json)
meltsim_add_test(NAME verification_render LABEL verification
  SOURCES test_render.cpp
  LIBS meltsim::studies meltsim::postprocess meltsim::solver VTK::IOImage VTK::CommonDataModel)
meltsim_add_test(NAME verification_output_files LABEL verification
  SOURCES test_output_files.cpp
  LIBS nlohmann_json::nlohmann_json VTK::IOXML VTK::CommonDataModel ${HDF5_C_LIBRARIES})
target_include_directories(verification_output_files PRIVATE ${HDF5_C_INCLUDE_DIRS})
meltsim_add_test(NAME verification_apparatus_run LABEL verification
  SOURCES test_apparatus_run.cpp
  LIBS nlohmann_json::nlohmann_json VTK::IOXML VTK::CommonDataModel)
meltsim_add_test(NAME verification_study_command LABEL verification
  SOURCES test_study_command.cpp
  LIBS nlohmann_json::nlohmann_json)
# Empty when mpirun is missing: the MPI test skips, saying so.
target_compile_definitions(verification_study_command PRIVATE MELTSIM_MPIRUN="${MELTSIM_MPIRUN}")
meltsim_add_test(NAME verification_bad_input LABEL verification
  SOURCES test_bad_input.cpp
  LIBS nlohmann_json::nlohmann_json)
meltsim_add_test(NAME verification_checkpoint LABEL verification
  SOURCES test_checkpoint.cpp
  LIBS nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
target_include_directories(verification_checkpoint PRIVATE ${HDF5_C_INCLUDE_DIRS})
meltsim_add_test(NAME verification_exact_surfaces LABEL verification
  SOURCES test_exact_surfaces.cpp
  LIBS meltsim::solver meltsim::geometry)
