meltsim_add_test(NAME unit_geometry LABEL unit
  SOURCES test_triangle_mesh.cpp test_stl.cpp
  LIBS meltsim::geometry)
meltsim_add_test(NAME unit_scene LABEL unit
  SOURCES test_units.cpp test_scene.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME unit_cli LABEL unit
  SOURCES test_cli.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME unit_dem LABEL unit
  SOURCES test_dem_core.cpp test_mesh_wall.cpp test_convection.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME unit_study LABEL unit
  SOURCES test_study.cpp
  LIBS meltsim::studies)
meltsim_add_test(NAME unit_melting_analysis LABEL unit
  SOURCES test_melting_analysis.cpp
  LIBS meltsim::solver)
meltsim_add_test(NAME unit_no_allocation LABEL unit
  SOURCES test_no_allocation.cpp
  LIBS meltsim::solver OpenMP::OpenMP_CXX)
meltsim_add_test(NAME unit_run_writer LABEL unit
  SOURCES test_run_writer.cpp
  LIBS meltsim::postprocess)
