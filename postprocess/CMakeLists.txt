# Postprocess: writers (VTK XML), later analysis, off-screen rendering, plots and reports.
add_library(meltsim_postprocess
  src/geometry_writer_vtk.cpp
  src/geometry_outputs.cpp
  src/run_writer.cpp
  src/particles_writer_vtk.cpp
  src/fluid_writer_vtk.cpp
  src/parts_writer_vtk.cpp
  src/run_h5.cpp
  src/checkpoint_h5.cpp
  src/vtk_write_vtk.cpp
  src/run_folder.cpp
  src/display.cpp
  src/render_vtk.cpp
  src/report.cpp
  src/html.cpp
  src/chart_vtk.cpp
)
add_library(meltsim::postprocess ALIAS meltsim_postprocess)
target_include_directories(meltsim_postprocess PUBLIC include)
target_link_libraries(meltsim_postprocess
  PUBLIC meltsim::solver
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOImage VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingAnnotation VTK::RenderingFreeType VTK::RenderingContext2D VTK::RenderingContextOpenGL2
          VTK::ChartsCore VTK::ViewsContext2D VTK::FiltersSources VTK::FiltersModeling VTK::InteractionStyle
          ${HDF5_C_LIBRARIES})
target_include_directories(meltsim_postprocess PRIVATE ${HDF5_C_INCLUDE_DIRS})
vtk_module_autoinit(TARGETS meltsim_postprocess MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOXML
  VTK::IOImage VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingAnnotation VTK::RenderingFreeType
  VTK::RenderingContext2D VTK::RenderingContextOpenGL2 VTK::ChartsCore VTK::ViewsContext2D VTK::InteractionStyle)
