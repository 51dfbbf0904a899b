#include <meltsim/geometry/surface_query.hpp>
#include <meltsim/geometry/voxel_mask.hpp>
#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/postprocess/geometry_writer.hpp>
#include <meltsim/postprocess/output_error.hpp>

#include <cerrno>
#include <cmath>
#include <fstream>

namespace meltsim::postprocess {

using nlohmann::json;

namespace {
double relative_difference(double mesh, double analytic) { return analytic > 0 ? mesh / analytic - 1 : 0.0; }

json volumes(double mesh, double analytic) {
  json j;
  j["volume_mesh_m3"] = mesh;
  if (analytic > 0) {
    j["volume_analytic_m3"] = analytic;
    j["volume_relative_difference"] = relative_difference(mesh, analytic);
  } else {
    j["volume_analytic_m3"] = nullptr;  // no formula for this shape (user mesh, grooved fluid region)
    j["volume_relative_difference"] = nullptr;
  }
  return j;
}
}  // namespace

void write_text_atomically(const std::filesystem::path& file, const std::string& text) {
  auto tmp = file;
  tmp += ".tmp";
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) discard_temporary(tmp, file, errno);
  }
  rename_into_place(tmp, file);
}

GeometryOutputs write_geometry_outputs(const solver::Scene& scene, const geometry::GeometryModel& model,
                                       const std::filesystem::path& out_dir, geometry::StlFormat format) {
  GeometryOutputs out;
  json& report = out.report;
  report["scene"] = scene.name();
  report["kind"] = scene.resolved["geometry"]["kind"];
  report["units"] = "SI (m, m^2, m^3)";
  report["parts"] = json::array();
  for (const auto& part : model.parts) {
    const auto file = out_dir / (part.name + ".stl");
    geometry::write_stl(file, part.mesh, format, part.name);
    out.files.push_back(file);
    const geometry::MeshReport check = geometry::check_mesh(part.mesh);
    json j;
    j["name"] = part.name;
    j["file"] = file.filename().string();
    j["triangles"] = check.triangles;
    j["closed"] = check.closed;
    j["outward_oriented"] = check.outward_oriented;
    j["self_intersections"] = check.self_intersections;
    j["area_mesh_m2"] = check.area;
    j.update(volumes(check.volume, part.analytic_volume));
    const auto b = part.mesh.bounds();
    j["bounds_m"] = {{b.lo.x(), b.lo.y(), b.lo.z()}, {b.hi.x(), b.hi.y(), b.hi.z()}};
    report["parts"].push_back(j);
  }
  if (model.fluid) {
    const auto& f = *model.fluid;
    json j;
    j["file"] = "fluid.msh";
    j["tetrahedra"] = f.tetrahedra;
    j["nodes"] = f.nodes;
    j.update(volumes(f.mesh_volume, f.analytic_volume));
    // The solver's Cartesian grid over the same region (cell-centre sub-points inside the domain).
    const double cell = scene.resolved["physics"]["fluid"]["cell_size"];
    const geometry::SurfaceQuery inside(f.boundary);
    const auto grid = geometry::CartesianGrid::covering(f.boundary.bounds(), cell);
    const auto mask = geometry::build_voxel_mask(grid, [&](const geometry::Vec3& p) { return inside.inside(p); }, 4);
    j["grid"] = {{"cell_size_m", cell},
                 {"cells", {grid.n[0], grid.n[1], grid.n[2]}},
                 {"fluid_cells", mask.fluid_cells()},
                 {"fluid_volume_m3", mask.fluid_volume()}};
    report["fluid"] = j;
  }
  const auto vtp = out_dir / "geometry.vtp";
  write_geometry_vtp(vtp, model);
  out.files.push_back(vtp);
  const auto json_file = out_dir / "geometry.json";
  write_text_atomically(json_file, report.dump(2) + "\n");
  out.files.push_back(json_file);
  return out;
}

}  // namespace meltsim::postprocess
