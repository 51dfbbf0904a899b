# Scene layer: schema, units, materials, scene -> geometry parameters. Builds without gmsh and CGAL
# (what `meltsim check` and the scene fuzz target need).
add_library(meltsim_scene
  src/units.cpp
  src/scene/schema_resolver.cpp
  src/scene/scene.cpp
  src/scene/numerics_preset.cpp
  src/scene/materials.cpp
  src/scene/scene_geometry.cpp
)
add_library(meltsim::scene ALIAS meltsim_scene)
target_include_directories(meltsim_scene PUBLIC include PRIVATE src)
target_link_libraries(meltsim_scene PUBLIC meltsim::geometry_core nlohmann_json::nlohmann_json)

# Solver: scene -> simulation: the scene's parts built, the DEM (particles, contacts, walls, time
# loop), the particle shell (heat/melting) model, the fluid.
add_library(meltsim_solver
  src/scene/scene_build.cpp
  src/dem/particles.cpp
  src/dem/neighbor_list.cpp
  src/dem/force_kernel.cpp
  src/dem/simd_hertz_history.cpp
  src/dem/simd_hertz_history_avx2.cpp
  src/dem/motion.cpp
  src/dem/mesh_wall.cpp
  src/dem/grooved_ring.cpp
  src/dem/box_surfaces.cpp
  src/dem/walls.cpp
  src/dem/dem_system.cpp
  src/dem/team_choice.cpp
  src/heat/shell_model.cpp
  src/heat/convection.cpp
  src/heat/thermal_system.cpp
  src/fluid/grid.cpp
  src/fluid/void_fraction.cpp
  src/fluid/melt_field.cpp
  src/fluid/fluid_energy.cpp
  src/fluid/drag.cpp
  src/fluid/fluid_system.cpp
  src/fluid/swept_cells.cpp
  src/fluid/flow_topology.cpp
  src/fluid/stencil_solver.cpp
  src/fluid/stencil_multigrid.cpp
  src/fluid/vof_transport.cpp
  src/fluid/flow_solver.cpp
  src/fluid/flow_momentum.cpp
  src/fluid/flow_projection.cpp
  src/fluid/surface_tension.cpp
  src/fluid/flow_coupling.cpp
  src/fluid/dam_break.cpp
  src/particle_fill.cpp
  src/melting_analysis.cpp
  src/state_archive.cpp
  src/simulation.cpp
)
add_library(meltsim::solver ALIAS meltsim_solver)
target_include_directories(meltsim_solver PUBLIC include PRIVATE src)
target_link_libraries(meltsim_solver PUBLIC meltsim::scene meltsim::geometry nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

meltsim_embed_text(TARGET meltsim_scene NAMESPACE meltsim::solver SYMBOL embedded_schema
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/schema/scene.schema.json)
file(GLOB MELTSIM_MATERIAL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/materials/*.json)
list(SORT MELTSIM_MATERIAL_FILES)
list(LENGTH MELTSIM_MATERIAL_FILES MELTSIM_MATERIAL_COUNT)
meltsim_embed_text(TARGET meltsim_scene NAMESPACE meltsim::solver SYMBOL embedded_materials
  FILES ${MELTSIM_MATERIAL_FILES})
target_compile_definitions(meltsim_scene PRIVATE MELTSIM_MATERIAL_COUNT=${MELTSIM_MATERIAL_COUNT})
