// meltsim render RUNDIR --out DIR: the report images of a run, off-screen (a private Xvfb when
// DISPLAY is unset).
#include "cli.hpp"

#include <meltsim/postprocess/display.hpp>
#include <meltsim/postprocess/render.hpp>

#include <chrono>
#include <cstdio>

namespace meltsim::app {

Command add_render_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "Render a run's images off-screen (PNG): particles by temperature, molten mass");
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto size = std::make_shared<std::string>("1280x960");
  auto options = std::make_shared<postprocess::RenderOptions>();
  std::string names;
  for (const auto& n : postprocess::image_names()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("rundir", *run_dir, "A run folder (what meltsim run --out wrote)")->required();
  cmd->add_option("--out", *out, "Folder for the images (default: RUNDIR/images)");
  cmd->add_option("--size", *size, "Image size in pixels, WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--image", options->images, "An image to render (repeatable; default: all): " + names);
  cmd->add_option("--azimuth", options->azimuth, "Camera turned about the vertical from the front view, degrees")
      ->capture_default_str();
  cmd->add_option("--elevation", options->elevation, "Camera raised above the front view, degrees")->capture_default_str();
  return {cmd, [=] {
            int w = 0, h = 0;
            char tail = 0;
            if (std::sscanf(size->c_str(), "%dx%d%c", &w, &h, &tail) != 2)
              throw UsageError("--size " + *size + ": expected WIDTHxHEIGHT in pixels, e.g. 1280x960");
            options->width = w, options->height = h;
            const std::string dir = out->empty() ? *run_dir + "/images" : *out;
            try {
              postprocess::check_render_inputs(*run_dir, *options);  // before an X server is started
              const auto start = std::chrono::steady_clock::now();
              prepare_output_dir(dir);
              postprocess::VirtualDisplay display;
              const auto images = postprocess::render_run(*run_dir, dir, *options);
              for (const auto& im : images) std::printf("%-12s %s (%.2f s)\n", im.name.c_str(), im.file.c_str(), im.seconds);
              const std::string where = display.started() ? " (on a private Xvfb " + display.name() + ")" : "";
              std::printf("%zu images, %dx%d px, in %.2f s%s\n", images.size(), w, h,
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), where.c_str());
            } catch (const postprocess::RenderInputError& e) {
              throw UsageError(e.what());
            }
            return int(kOk);
          }};
}

}  // namespace meltsim::app
