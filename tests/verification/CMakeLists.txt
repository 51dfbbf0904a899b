meltsim_add_test(NAME verification_apparatus_geometry LABEL verification WHOLE
  SOURCES test_apparatus_geometry.cpp
  LIBS meltsim::geometry)
meltsim_add_test(NAME verification_surface_query LABEL verification
  SOURCES test_surface_query.cpp
  LIBS meltsim::geometry OpenMP::OpenMP_CXX)
