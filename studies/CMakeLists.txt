# Studies: a study file -> cases (base scene + overrides), run as child processes locally, as an MPI
# task farm or as a Slurm array; results.csv, plots and the study report.
add_library(meltsim_studies
  src/study.cpp
  src/case_name.cpp
  src/case_folder.cpp
  src/local_runner.cpp
  src/mpi_farm.cpp
  src/slurm_export.cpp
  src/results.cpp
  src/plots.cpp
  src/study_report.cpp
)
add_library(meltsim::studies ALIAS meltsim_studies)
target_include_directories(meltsim_studies PUBLIC include)
target_link_libraries(meltsim_studies PUBLIC meltsim::postprocess meltsim::solver)

# MPI only in src/mpi_farm.cpp (its C API: the C++ bindings are off); without it the farm reports that this build has none.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_link_libraries(meltsim_studies PRIVATE MPI::MPI_C)
  set_source_files_properties(src/mpi_farm.cpp PROPERTIES COMPILE_DEFINITIONS "MELTSIM_WITH_MPI=1;OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
endif()
# For the test of the farm (skipped without it).
find_program(MELTSIM_MPIRUN NAMES mpirun mpiexec)
