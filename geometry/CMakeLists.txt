# Geometry: parametric parts (gmsh OCC), triangle meshes, STL, CGAL checks and queries, voxel masks.
add_library(meltsim_geometry
  src/triangle_mesh.cpp
  src/params.cpp
  src/analytic.cpp
  src/gmsh_session.cpp
  src/apparatus_gmsh.cpp
  src/box_gmsh.cpp
  src/extruder_gmsh.cpp
  src/analytic_extruder.cpp
  src/params_extruder.cpp
  src/mesh_check_cgal.cpp
  src/surface_query_cgal.cpp
  src/stl.cpp
  src/voxel_mask.cpp
)
add_library(meltsim::geometry ALIAS meltsim_geometry)
target_include_directories(meltsim_geometry PUBLIC include)
target_link_libraries(meltsim_geometry
  PUBLIC Eigen3::Eigen
  PRIVATE meltsim::gmsh CGAL::CGAL OpenMP::OpenMP_CXX)
