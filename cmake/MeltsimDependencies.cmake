# Every third-party dependency comes from Debian's packages (scripts/setup installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# CGAL 5.5 is header-only; keep its includes inside geometry/src/*_cgal.cpp.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)

# gmsh 4.8 ships no CMake config: find the header and the library directly.
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY NAMES gmsh REQUIRED)
add_library(meltsim::gmsh INTERFACE IMPORTED)
target_include_directories(meltsim::gmsh INTERFACE ${GMSH_INCLUDE_DIR})
target_link_libraries(meltsim::gmsh INTERFACE ${GMSH_LIBRARY})

find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOImage
  RenderingCore RenderingOpenGL2 RenderingAnnotation RenderingFreeType RenderingContext2D RenderingContextOpenGL2
  ChartsCore ViewsContext2D FiltersSources FiltersModeling InteractionStyle)

# valijson is header-only (Debian: libvalijson-dev)
find_path(VALIJSON_INCLUDE_DIR valijson/schema.hpp REQUIRED)

# HDF5 1.10 has no CMake config: FindHDF5 with the C library (run.h5); includes stay in
# postprocess/src/run_h5.cpp.
find_package(HDF5 REQUIRED COMPONENTS C)
