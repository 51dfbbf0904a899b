// meltsim geometry SCENE --out DIR: the scene's parts as STL, the fluid volume mesh, checks.
#include "cli.hpp"

#include <meltsim/postprocess/geometry_outputs.hpp>
#include <meltsim/solver/scene.hpp>
#include <meltsim/solver/scene_geometry.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

namespace meltsim::app {

Command add_geometry_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("geometry", "Generate a scene's geometry: STL per part, fluid.msh, geometry.json, geometry.vtp");
  auto opts = std::make_shared<SceneOptions>();
  opts->add_to(*cmd);
  auto out = std::make_shared<std::string>("geometry-out");
  auto format = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--out,-o", *out, "Output folder")->capture_default_str();
  cmd->add_option("--format", *format, "STL format (default: the scene's geometry.mesh.stl_format)")
      ->check(CLI::IsMember({"binary", "ascii"}));
  cmd->add_flag("--quiet,-q", *quiet, "Print only errors");
  return {cmd, [opts, out, format, quiet] {
            const auto start = std::chrono::steady_clock::now();
            const auto scene = solver::load_scene(opts->scene, opts->overrides);
            solver::geometry_spec(scene);  // refuse bad parameters before touching the output folder
            prepare_output_dir(*out);
            const std::string fmt = !format->empty() ? *format
                                    : scene.resolved["geometry"].contains("mesh")
                                        ? scene.resolved["geometry"]["mesh"]["stl_format"].get<std::string>()
                                        : "binary";
            const auto model = solver::build_geometry(scene, {true, std::filesystem::path(*out) / "fluid.msh"});
            const auto written = postprocess::write_geometry_outputs(
                scene, model, *out, fmt == "ascii" ? geometry::StlFormat::ascii : geometry::StlFormat::binary);
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (*quiet) return int(kOk);
            std::printf("%-12s %10s %8s %9s %14s %14s %9s\n", "part", "triangles", "closed", "outward",
                        "volume [cm3]", "analytic [cm3]", "diff [%]");
            for (const auto& p : written.report["parts"]) {
              std::printf("%-12s %10zu %8s %9s %14.4f", p["name"].get<std::string>().c_str(),
                          p["triangles"].get<std::size_t>(), p["closed"].get<bool>() ? "yes" : "NO",
                          p["outward_oriented"].get<bool>() ? "yes" : "NO", p["volume_mesh_m3"].get<double>() * 1e6);
              if (p["volume_analytic_m3"].is_null()) std::printf(" %14s %9s\n", "-", "-");
              else std::printf(" %14.4f %9.3f\n", p["volume_analytic_m3"].get<double>() * 1e6,
                               p["volume_relative_difference"].get<double>() * 100);
            }
            if (written.report.contains("fluid")) {
              const auto& f = written.report["fluid"];
              std::printf("%-12s %10zu tetrahedra, volume %.4f cm3, Cartesian grid %zu fluid cells of %.4g mm\n",
                          "fluid", f["tetrahedra"].get<std::size_t>(), f["volume_mesh_m3"].get<double>() * 1e6,
                          f["grid"]["fluid_cells"].get<std::size_t>(), f["grid"]["cell_size_m"].get<double>() * 1e3);
            }
            std::printf("\nwrote %zu files to %s/ in %.2f s:\n", written.files.size() + (model.fluid ? 1 : 0),
                        out->c_str(), seconds);
            for (const auto& f : written.files) std::printf("  %s\n", f.string().c_str());
            if (model.fluid) std::printf("  %s\n", (std::filesystem::path(*out) / "fluid.msh").string().c_str());
            return int(kOk);
          }};
}

}  // namespace meltsim::app
