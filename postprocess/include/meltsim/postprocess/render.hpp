#pragma once
// Report images of a run folder (what `meltsim run` wrote), rendered off-screen with VTK:
//   particles     the last snapshot's particles as spheres of their diameter, coloured by surface
//                 temperature (degC, scalar bar), in the outline of the bed and among the mesh parts
//                 (translucent, in their pose of that snapshot)
//   sequence      six snapshots from first to last in one picture, one colour scale
//   molten_mass   molten mass over time (timeseries.csv: molten_mass_percent and zeta_eq28_percent),
//                 a VTK chart with titled axes
//   geometry      the mesh parts alone (last pose), one colour each
//   melt_fraction the fluid's melt fraction in the vertical plane y = const through the bed (the
//                 prechamber of the apparatus), walls grey
// Without a list, render_run renders those the folder has the files for (available_images).
// Debian's VTK renders only through X: hold a VirtualDisplay (display.hpp) while rendering.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace meltsim::postprocess {

// A run folder or an option that cannot be rendered: the message names the file or the option.
struct RenderInputError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct RenderOptions {
  int width = 1280, height = 960;   // px
  std::vector<std::string> images;  // image names; empty: all of image_names()
  double azimuth = 30, elevation = 20;  // degrees, the camera turned from the front view (looking along +y)
};

// The images render_run knows, in the order it renders them.
const std::vector<std::string>& image_names();
// Those of them run_dir has the outputs for (no geometry without mesh parts, no melt_fraction
// without a fluid).
std::vector<std::string> available_images(const std::filesystem::path& run_dir);

struct RenderedImage {
  std::string name;
  std::filesystem::path file;  // OUT/NAME.png
  double seconds = 0;          // wall time of this image
};

// The checks render_run makes before it renders (the folder, the image names, the size), so that a
// caller can fail before it starts an X server. Throws RenderInputError.
void check_render_inputs(const std::filesystem::path& run_dir, const RenderOptions& options);

// Renders the chosen images of run_dir into out (created), PNG files written atomically. Throws
// RenderInputError for a folder without the outputs an image needs, an unknown image name or a
// size below 1 px; std::runtime_error when VTK cannot render or write.
std::vector<RenderedImage> render_run(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                                      const RenderOptions& options);

// The molten-mass chart's axes as VTK laid them out (for checks): titles and the visible ranges.
struct ChartAxes {
  std::string x_title, y_title;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  int series = 0;
};
ChartAxes molten_mass_axes(const std::filesystem::path& run_dir, const RenderOptions& options);

}  // namespace meltsim::postprocess
