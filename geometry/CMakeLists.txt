# Geometry core: triangle meshes, STL, parameter checks. No gmsh, no CGAL: the scene layer and the
# fuzz targets (tests/fuzz) need only this.
add_library(meltsim_geometry_core
  src/triangle_mesh.cpp
  src/params.cpp
  src/params_extruder.cpp
  src/stl.cpp
)
add_library(meltsim::geometry_core ALIAS meltsim_geometry_core)
target_include_directories(meltsim_geometry_core PUBLIC include)
target_link_libraries(meltsim_geometry_core PUBLIC Eigen3::Eigen)

# Geometry: parametric parts (gmsh OCC), CGAL checks and queries, voxel masks, on top of the core.
add_library(meltsim_geometry
  src/analytic.cpp
  src/gmsh_session.cpp
  src/apparatus_gmsh.cpp
  src/box_gmsh.cpp
  src/extruder_gmsh.cpp
  src/analytic_extruder.cpp
  src/mesh_check_cgal.cpp
  src/surface_query_cgal.cpp
  src/voxel_mask.cpp
)
add_library(meltsim::geometry ALIAS meltsim_geometry)
target_include_directories(meltsim_geometry PUBLIC include)
target_link_libraries(meltsim_geometry
  PUBLIC meltsim::geometry_core
  PRIVATE meltsim::gmsh CGAL::CGAL OpenMP::OpenMP_CXX)
