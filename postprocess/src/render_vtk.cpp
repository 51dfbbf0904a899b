// The report images with VTK, off-screen (needs an X display: display.hpp).
#include <meltsim/postprocess/render.hpp>

#include "run_folder.hpp"
#include "vtk_write.hpp"

#include <vtkActor.h>
#include <vtkCellData.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataSetMapper.h>
#include <vtkImageData.h>
#include <vtkInformation.h>
#include <vtkMultiBlockDataSet.h>
#include <vtkAxis.h>
#include <vtkCamera.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkGlyph3DMapper.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkOutlineFilter.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLMultiBlockDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace meltsim::postprocess {

namespace {
constexpr double kCelsius = 273.15;

void check(const RenderOptions& o) {
  if (o.width < 1 || o.height < 1)
    throw RenderInputError("--size: width and height must be at least 1 px (got " + std::to_string(o.width) + "x" +
                           std::to_string(o.height) + ")");
  for (const auto& name : o.images)
    if (std::find(image_names().begin(), image_names().end(), name) == image_names().end()) {
      std::string valid;
      for (const auto& n : image_names()) valid += (valid.empty() ? "" : ", ") + n;
      throw RenderInputError("Unknown image '" + name + "'. Valid: " + valid);
    }
}

// A particle snapshot with its surface temperature in degC (temperature_degC) and that range.
struct Particles {
  vtkSmartPointer<vtkPolyData> poly;
  double lo = 0, hi = 0;  // degC
};

Particles read_particles(const std::filesystem::path& file) {
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(file.string().c_str());
  reader->Update();
  Particles p{reader->GetOutput(), 1e300, -1e300};
  auto* kelvin = p.poly->GetPointData()->GetArray("temperature");
  if (!kelvin || !p.poly->GetPointData()->GetArray("diameter"))
    throw RenderInputError(file.string() + ": no particle arrays 'temperature' and 'diameter'");
  vtkNew<vtkDoubleArray> celsius;
  celsius->SetName("temperature_degC");
  celsius->SetNumberOfTuples(p.poly->GetNumberOfPoints());
  for (vtkIdType i = 0; i < p.poly->GetNumberOfPoints(); ++i) {
    const double t = kelvin->GetTuple1(i) - kCelsius;
    celsius->SetValue(i, t), p.lo = std::min(p.lo, t), p.hi = std::max(p.hi, t);
  }
  p.poly->GetPointData()->AddArray(celsius);
  return p;
}

vtkSmartPointer<vtkLookupTable> temperature_colours(double lo, double hi) {
  if (!(hi - lo >= 0.1)) lo = std::min(lo, hi) - 0.5, hi = lo + 1.1;  // a uniform bed still gets a readable bar
  auto lut = vtkSmartPointer<vtkLookupTable>::New();  // blue (cold) to red (hot)
  lut->SetHueRange(0.667, 0.0);
  lut->SetTableRange(lo, hi);
  lut->Build();
  return lut;
}

// The particles as spheres of their diameter coloured by temperature, and the bed's outline.
void add_particles(vtkRenderer* renderer, vtkPolyData* poly, vtkLookupTable* lut) {
  vtkNew<vtkSphereSource> sphere;  // diameter 1: scaled by each particle's diameter
  sphere->SetRadius(0.5);
  sphere->SetThetaResolution(16);
  sphere->SetPhiResolution(12);
  vtkNew<vtkGlyph3DMapper> glyphs;
  glyphs->SetInputData(poly);
  glyphs->SetSourceConnection(sphere->GetOutputPort());
  glyphs->SetScaleArray("diameter");
  glyphs->SetScaleModeToScaleByMagnitude();
  glyphs->SetScalarModeToUsePointFieldData();
  glyphs->SelectColorArray("temperature_degC");
  glyphs->SetLookupTable(lut);
  glyphs->UseLookupTableScalarRangeOn();
  glyphs->ScalarVisibilityOn();
  vtkNew<vtkActor> particles;
  particles->SetMapper(glyphs);
  vtkNew<vtkOutlineFilter> outline;
  outline->SetInputData(poly);
  vtkNew<vtkPolyDataMapper> outline_mapper;
  outline_mapper->SetInputConnection(outline->GetOutputPort());
  vtkNew<vtkActor> box;
  box->SetMapper(outline_mapper);
  box->GetProperty()->SetColor(0.2, 0.2, 0.2);
  renderer->SetBackground(1, 1, 1);
  renderer->AddActor(particles);
  renderer->AddActor(box);
}

// The mesh parts of one snapshot (a parts_NNNNN.vtm), by name.
struct Part {
  std::string name;
  vtkSmartPointer<vtkPolyData> poly;
};

std::vector<Part> read_parts(const std::filesystem::path& vtm) {
  std::vector<Part> parts;
  if (vtm.empty()) return parts;
  vtkNew<vtkXMLMultiBlockDataReader> reader;
  reader->SetFileName(vtm.string().c_str());
  reader->Update();
  auto* blocks = vtkMultiBlockDataSet::SafeDownCast(reader->GetOutput());
  if (reader->GetErrorCode() != 0 || !blocks) throw RenderInputError(vtm.string() + ": not a readable multiblock file");
  for (unsigned b = 0; b < blocks->GetNumberOfBlocks(); ++b) {
    auto* poly = vtkPolyData::SafeDownCast(blocks->GetBlock(b));
    if (!poly) throw RenderInputError(vtm.string() + ": block " + std::to_string(b) + " is missing or not a surface");
    const char* name = blocks->HasMetaData(b) ? blocks->GetMetaData(b)->Get(vtkCompositeDataSet::NAME()) : nullptr;
    parts.push_back({name ? name : "part " + std::to_string(b), poly});
  }
  return parts;
}

// A colour per part (by position), named for the captions.
struct Colour {
  const char* name;
  double rgb[3];
};
constexpr Colour kPartColours[] = {{"grey", {0.62, 0.64, 0.68}}, {"blue", {0.45, 0.62, 0.88}}, {"orange", {0.95, 0.62, 0.25}},
                                   {"green", {0.52, 0.76, 0.46}}, {"violet", {0.7, 0.55, 0.85}}};
const Colour& part_colour(std::size_t k) { return kPartColours[k % (sizeof kPartColours / sizeof kPartColours[0])]; }

// The parts as surfaces; translucent ones (opacity < 1) let the particles inside show.
void add_parts(vtkRenderer* renderer, const std::vector<Part>& parts, double opacity) {
  for (std::size_t k = 0; k < parts.size(); ++k) {
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(parts[k].poly);
    mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(part_colour(k).rgb[0], part_colour(k).rgb[1], part_colour(k).rgb[2]);
    actor->GetProperty()->SetOpacity(opacity);
    renderer->AddActor(actor);
  }
  if (opacity < 1) renderer->SetUseDepthPeeling(1), renderer->SetMaximumNumberOfPeels(8);
}

std::string parts_legend(const std::vector<Part>& parts) {
  std::string text;
  for (std::size_t k = 0; k < parts.size(); ++k)
    text += (k ? ", " : "") + parts[k].name + " (" + part_colour(k).name + ")";
  return text;
}

void add_scalar_bar(vtkRenderer* renderer, vtkLookupTable* lut, const RenderOptions& o, double x = 0.84, double width = 0.1,
                    const char* title = "surface T [degC]", const char* format = "%.1f") {
  vtkNew<vtkScalarBarActor> bar;
  bar->SetLookupTable(lut);
  bar->SetTitle(title);
  bar->SetNumberOfLabels(5);
  bar->SetLabelFormat(format);
  bar->SetPosition(x, 0.1);
  bar->SetWidth(width);
  bar->SetHeight(0.8);
  bar->UnconstrainedFontSizeOn();
  for (auto* t : {bar->GetTitleTextProperty(), bar->GetLabelTextProperty()})
    t->SetColor(0, 0, 0), t->ItalicOff(), t->BoldOff(), t->SetFontSize(std::max(12, o.height / 45));
  renderer->AddActor2D(bar);
}

void add_caption(vtkRenderer* renderer, const std::string& text, int size) {
  vtkNew<vtkTextActor> caption;
  caption->SetInput(text.c_str());
  caption->GetTextProperty()->SetColor(0, 0, 0);
  caption->GetTextProperty()->SetFontSize(size);
  caption->SetPosition(10, 10);
  renderer->AddActor2D(caption);
}

// b grown by `margin` of its largest side on every side
std::array<double, 6> grown(const double* b, double margin) {
  const double side = std::max({b[1] - b[0], b[3] - b[2], b[5] - b[4]});
  return {b[0] - margin * side, b[1] + margin * side, b[2] - margin * side,
          b[3] + margin * side, b[4] - margin * side, b[5] + margin * side};
}

std::string caption_of(const detail::Snapshot& snap, vtkPolyData* poly) {
  char text[200];
  if (std::isfinite(snap.time))
    std::snprintf(text, sizeof text, "t = %.3f s, %lld particles", snap.time, (long long)poly->GetNumberOfPoints());
  else
    std::snprintf(text, sizeof text, "%s, %lld particles", snap.file.filename().c_str(), (long long)poly->GetNumberOfPoints());
  return text;
}

// The front view (looking along +y, z up) of `bounds`, turned by the options.
void aim(vtkRenderer* renderer, const double* b, const RenderOptions& o) {
  const double c[3] = {0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])};
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(c);
  camera->SetPosition(c[0], c[1] - 1.0, c[2]);
  camera->SetViewUp(0, 0, 1);
  camera->Azimuth(o.azimuth);
  camera->Elevation(o.elevation);
  camera->OrthogonalizeViewUp();
  renderer->ResetCamera(b);
  renderer->ResetCameraClippingRange();  // the parts reach beyond b: do not cut them at the near plane
}

vtkSmartPointer<vtkRenderWindow> offscreen_window(const RenderOptions& o) {
  auto window = vtkSmartPointer<vtkRenderWindow>::New();
  window->SetOffScreenRendering(1);
  window->SetSize(o.width, o.height);
  window->SetAlphaBitPlanes(1);  // depth peeling for the translucent parts
  window->SetMultiSamples(0);
  return window;
}

void particles_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  const auto snap = detail::last_particle_snapshot(run_dir);
  const Particles p = read_particles(snap.file);
  if (p.poly->GetNumberOfPoints() == 0) throw RenderInputError(snap.file.string() + ": no particles");
  const auto lut = temperature_colours(p.lo, p.hi);
  vtkNew<vtkRenderer> renderer;
  add_particles(renderer, p.poly, lut);
  const auto parts = read_parts(detail::companion(snap.file, "parts"));
  add_parts(renderer, parts, 0.2);
  add_scalar_bar(renderer, lut, o);
  add_caption(renderer, caption_of(snap, p.poly) + (parts.empty() ? "" : "; " + parts_legend(parts)),
              std::max(12, o.height / 40));
  auto window = offscreen_window(o);
  window->AddRenderer(renderer);
  aim(renderer, grown(p.poly->GetBounds(), parts.empty() ? 0.0 : 0.15).data(), o);
  detail::write_window_png(window, file);
}

// Six snapshots spread over the run (first to last) in a 3 x 2 grid, one camera and one colour
// scale for all: the bed heating, melting and shrinking.
void sequence_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  const auto all = detail::particle_snapshots(run_dir);
  constexpr int kPanels = 6;
  std::vector<detail::Snapshot> picked;
  for (int k = 0; k < kPanels && !all.empty(); ++k) {
    const std::size_t at = all.size() == 1 ? 0 : std::size_t(std::lround(double(k) * double(all.size() - 1) / (kPanels - 1)));
    if (picked.empty() || picked.back().file != all[at].file) picked.push_back(all[at]);
  }
  std::vector<Particles> parts;
  double lo = 1e300, hi = -1e300, bounds[6] = {1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  for (const auto& s : picked) {
    parts.push_back(read_particles(s.file));
    const Particles& p = parts.back();
    if (p.poly->GetNumberOfPoints() == 0) continue;
    lo = std::min(lo, p.lo), hi = std::max(hi, p.hi);
    const double* b = p.poly->GetBounds();
    for (int d = 0; d < 3; ++d) bounds[2 * d] = std::min(bounds[2 * d], b[2 * d]), bounds[2 * d + 1] = std::max(bounds[2 * d + 1], b[2 * d + 1]);
  }
  if (!(hi >= lo)) throw RenderInputError(run_dir.string() + "/vtk: the particle snapshots hold no particles");
  const auto lut = temperature_colours(lo, hi);
  auto window = offscreen_window(o);
  vtkNew<vtkRenderer> page;  // white under the panels (fewer than six snapshots leave some empty)
  page->SetBackground(1, 1, 1);
  window->AddRenderer(page);
  const int font = std::max(10, o.height / 50);
  for (std::size_t k = 0; k < picked.size(); ++k) {
    vtkNew<vtkRenderer> renderer;
    const double x0 = 0.84 * double(k % 3) / 3, y0 = k < 3 ? 0.5 : 0.0;  // the bar on the right
    renderer->SetViewport(x0, y0, x0 + 0.84 / 3, y0 + 0.5);
    window->AddRenderer(renderer);  // first: the camera fits the panel's aspect
    add_particles(renderer, parts[k].poly, lut);
    const auto walls = read_parts(detail::companion(picked[k].file, "parts"));
    add_parts(renderer, walls, 0.2);
    add_caption(renderer, caption_of(picked[k], parts[k].poly), font);
    aim(renderer, grown(bounds, walls.empty() ? 0.0 : 0.15).data(), o);
  }
  vtkNew<vtkRenderer> legend;  // the scalar bar's strip
  legend->SetViewport(0.84, 0, 1, 1);
  legend->SetBackground(1, 1, 1);
  add_scalar_bar(legend, lut, o, 0.15, 0.6);
  window->AddRenderer(legend);
  detail::write_window_png(window, file);
}

// The mesh parts alone in the last snapshot's pose, opaque, one colour each (named in the caption).
void geometry_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  const auto vtms = detail::snapshot_files(run_dir, "parts");
  if (vtms.empty()) throw RenderInputError(run_dir.string() + "/vtk: no parts_*.vtm (the scene has no mesh parts)");
  const auto parts = read_parts(vtms.back());
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(1, 1, 1);
  add_parts(renderer, parts, 1.0);
  double b[6] = {1e300, -1e300, 1e300, -1e300, 1e300, -1e300};
  for (const auto& p : parts) {
    const double* pb = p.poly->GetBounds();
    for (int d = 0; d < 3; ++d) b[2 * d] = std::min(b[2 * d], pb[2 * d]), b[2 * d + 1] = std::max(b[2 * d + 1], pb[2 * d + 1]);
  }
  add_caption(renderer, parts_legend(parts), std::max(12, o.height / 40));
  auto window = offscreen_window(o);
  window->AddRenderer(renderer);
  aim(renderer, b, o);
  detail::write_window_png(window, file);
}

// The melt fraction (alpha_melt) of the last fluid snapshot in the vertical plane y = const through
// the bed (the centre of the last particle snapshot; the grid's centre without particles), seen
// straight on: one flat cell per grid cell, walls (closed cells) grey.
void melt_fraction_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  const auto vtis = detail::snapshot_files(run_dir, "fluid");
  if (vtis.empty()) throw RenderInputError(run_dir.string() + "/vtk: no fluid_*.vti (the run had no fluid, physics.fluid)");
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(vtis.back().string().c_str());
  reader->Update();
  vtkImageData* grid = reader->GetOutput();
  vtkDataArray* alpha = grid->GetCellData()->GetArray("alpha_melt");
  vtkDataArray* open = grid->GetCellData()->GetArray("open_fraction");
  if (reader->GetErrorCode() != 0 || !alpha || !open)
    throw RenderInputError(vtis.back().string() + ": no cell arrays 'alpha_melt' and 'open_fraction'");
  int dims[3];
  grid->GetDimensions(dims);
  const int nx = dims[0] - 1, ny = dims[1] - 1, nz = dims[2] - 1;
  const double* origin = grid->GetOrigin();
  const double h = grid->GetSpacing()[1];
  double y = origin[1] + 0.5 * ny * h;
  double time = NAN;
  if (!detail::snapshot_files(run_dir, "particles").empty()) {
    const auto snap = detail::last_particle_snapshot(run_dir);
    const Particles p = read_particles(snap.file);
    if (p.poly->GetNumberOfPoints() > 0) y = 0.5 * (p.poly->GetBounds()[2] + p.poly->GetBounds()[3]);
    if (detail::companion(snap.file, "fluid") == vtis.back()) time = snap.time;
  }
  const int j = std::clamp(int(std::floor((y - origin[1]) / h)), 0, ny - 1);
  vtkNew<vtkImageData> slice;  // one layer of cells: nx x 1 x nz
  slice->SetDimensions(nx + 1, 2, nz + 1);
  slice->SetOrigin(origin[0], origin[1] + j * h, origin[2]);
  slice->SetSpacing(grid->GetSpacing());
  vtkNew<vtkDoubleArray> shown;
  shown->SetName("melt_fraction");
  shown->SetNumberOfTuples(vtkIdType(nx) * nz);
  double most = 0;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      const vtkIdType c = i + vtkIdType(nx) * (j + vtkIdType(ny) * k);
      const double a = alpha->GetTuple1(c);
      shown->SetValue(i + vtkIdType(nx) * k, open->GetTuple1(c) > 0.5 ? a : NAN);
      if (open->GetTuple1(c) > 0.5) most = std::max(most, a);
    }
  slice->GetCellData()->SetScalars(shown);
  // air light blue, half melt amber, all melt dark red: an empty cell does not vanish into the page
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  constexpr int kColours = 256;
  lut->SetNumberOfTableValues(kColours);
  const double stops[3][3] = {{0.82, 0.9, 1.0}, {1.0, 0.72, 0.25}, {0.55, 0.0, 0.0}};
  for (int c = 0; c < kColours; ++c) {
    const double f = 2.0 * c / (kColours - 1);
    const int seg = std::min(1, int(f));
    const double w = f - seg;
    lut->SetTableValue(c, (1 - w) * stops[seg][0] + w * stops[seg + 1][0], (1 - w) * stops[seg][1] + w * stops[seg + 1][1],
                       (1 - w) * stops[seg][2] + w * stops[seg + 1][2], 1.0);
  }
  lut->SetTableRange(0.0, 1.0);
  lut->SetNanColor(0.55, 0.55, 0.55, 1.0);
  vtkNew<vtkDataSetMapper> mapper;
  mapper->SetInputData(slice);
  mapper->SetScalarModeToUseCellData();
  mapper->SetLookupTable(lut);
  mapper->UseLookupTableScalarRangeOn();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(1, 1, 1);
  renderer->AddActor(actor);
  add_scalar_bar(renderer, lut, o, 0.86, 0.08, "melt fraction [-]", "%.2f");
  char when[40] = "", text[200];
  if (std::isfinite(time)) std::snprintf(when, sizeof when, ", t = %.3f s", time);
  std::snprintf(text, sizeof text, "melt fraction in the plane y = %.1f mm%s; largest %.3g; grey: walls",
                1e3 * (origin[1] + (j + 0.5) * h), when, most);
  add_caption(renderer, text, std::max(12, o.height / 40));
  auto window = offscreen_window(o);
  window->AddRenderer(renderer);
  RenderOptions front = o;
  front.azimuth = 0, front.elevation = 0;  // straight on: the plane is the picture
  double b[6];
  slice->GetBounds(b);
  aim(renderer, b, front);
  renderer->GetActiveCamera()->ParallelProjectionOn();
  renderer->ResetCamera(b);
  detail::write_window_png(window, file);
}

// The chart of molten mass over time, ready to render (the view owns everything).
struct MoltenChart {
  vtkNew<vtkContextView> view;
  vtkNew<vtkChartXY> chart;
  vtkNew<vtkTable> table;
};

void build_molten_chart(const std::filesystem::path& run_dir, const RenderOptions& o, MoltenChart& m) {
  const auto s = detail::read_timeseries(run_dir);
  const auto file = run_dir / "timeseries.csv";
  const auto& t = s.column("time_s", file);
  const auto& molten = s.column("molten_mass_percent", file);
  const auto& zeta = s.column("zeta_eq28_percent", file);
  // What melted, apart from the solid that left the domain (absent in an older meltsim's run)
  const bool has_melted =
      std::find(s.names.begin(), s.names.end(), "melted_mass_percent") != s.names.end();
  const std::vector<double>* melted = has_melted ? &s.column("melted_mass_percent", file) : nullptr;
  vtkNew<vtkDoubleArray> ct, cm, cz, cd;
  ct->SetName("time [s]");
  cm->SetName("molten mass (molten_mass_percent)");
  cz->SetName("Eq. 28 (zeta_eq28_percent)");
  cd->SetName("melted, without the solid that left (melted_mass_percent)");
  for (std::size_t i = 0; i < t.size(); ++i) {
    ct->InsertNextValue(t[i]), cm->InsertNextValue(molten[i]), cz->InsertNextValue(zeta[i]);
    if (melted) cd->InsertNextValue((*melted)[i]);
  }
  m.table->AddColumn(ct);
  m.table->AddColumn(cm);
  m.table->AddColumn(cz);
  if (melted) m.table->AddColumn(cd);
  m.view->GetRenderer()->SetBackground(1, 1, 1);
  m.view->GetRenderWindow()->SetOffScreenRendering(1);
  m.view->GetRenderWindow()->SetSize(o.width, o.height);
  m.view->GetScene()->AddItem(m.chart);
  const unsigned char colours[3][3] = {{200, 30, 30}, {30, 60, 200}, {20, 140, 60}};
  for (int k = 0; k < (melted ? 3 : 2); ++k) {
    vtkPlot* line = m.chart->AddPlot(vtkChart::LINE);
    line->SetInputData(m.table, 0, k + 1);
    line->SetColor(colours[k][0], colours[k][1], colours[k][2], 255);
    line->SetWidth(2.0);
  }
  m.chart->GetAxis(vtkAxis::BOTTOM)->SetTitle("time [s]");
  m.chart->GetAxis(vtkAxis::LEFT)->SetTitle("molten mass [%]");
  m.chart->SetShowLegend(true);
  m.chart->SetTitle("Molten mass over time");
  const int font = std::max(12, o.height / 45);
  for (auto a : {vtkAxis::BOTTOM, vtkAxis::LEFT}) {
    m.chart->GetAxis(a)->GetTitleProperties()->SetFontSize(font);
    m.chart->GetAxis(a)->GetLabelProperties()->SetFontSize(font);
  }
  m.chart->GetTitleProperties()->SetFontSize(font + 2);
}

void molten_mass_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  MoltenChart m;
  build_molten_chart(run_dir, o, m);
  detail::write_window_png(m.view->GetRenderWindow(), file);
}
}  // namespace

const std::vector<std::string>& image_names() {
  static const std::vector<std::string> names{"particles", "sequence", "molten_mass", "geometry", "melt_fraction"};
  return names;
}

std::vector<std::string> available_images(const std::filesystem::path& run_dir) {
  std::vector<std::string> names;
  const bool particles = !detail::snapshot_files(run_dir, "particles").empty();
  if (particles) names.insert(names.end(), {"particles", "sequence"});
  if (std::filesystem::exists(run_dir / "timeseries.csv")) names.push_back("molten_mass");
  if (!detail::snapshot_files(run_dir, "parts").empty()) names.push_back("geometry");
  if (!detail::snapshot_files(run_dir, "fluid").empty()) names.push_back("melt_fraction");
  return names;
}

ChartAxes molten_mass_axes(const std::filesystem::path& run_dir, const RenderOptions& options) {
  check(options);
  MoltenChart m;
  build_molten_chart(run_dir, options, m);
  m.view->GetRenderWindow()->Render();  // lays the axes out
  ChartAxes a;
  vtkAxis* x = m.chart->GetAxis(vtkAxis::BOTTOM);
  vtkAxis* y = m.chart->GetAxis(vtkAxis::LEFT);
  a.x_title = x->GetTitle(), a.y_title = y->GetTitle();
  a.x_min = x->GetMinimum(), a.x_max = x->GetMaximum(), a.y_min = y->GetMinimum(), a.y_max = y->GetMaximum();
  a.series = int(m.chart->GetNumberOfPlots());
  return a;
}

void check_render_inputs(const std::filesystem::path& run_dir, const RenderOptions& options) {
  check(options);
  if (!std::filesystem::is_directory(run_dir)) throw RenderInputError(run_dir.string() + ": no such folder");
  if (!std::filesystem::exists(run_dir / "timeseries.csv") && !std::filesystem::exists(run_dir / "vtk"))
    throw RenderInputError(run_dir.string() + ": not a meltsim run folder (no timeseries.csv, no vtk/)");
  const auto names = options.images.empty() ? available_images(run_dir) : options.images;
  for (const auto& name : names) {
    if (name == "particles" || name == "sequence") detail::last_particle_snapshot(run_dir);
    if (name == "molten_mass") detail::read_timeseries(run_dir);
    if (name == "geometry" && detail::snapshot_files(run_dir, "parts").empty())
      throw RenderInputError("--image geometry: " + run_dir.string() + "/vtk has no parts_*.vtm (the scene has no mesh parts)");
    if (name == "melt_fraction" && detail::snapshot_files(run_dir, "fluid").empty())
      throw RenderInputError("--image melt_fraction: " + run_dir.string() + "/vtk has no fluid_*.vti (the run had no fluid)");
  }
}

std::vector<RenderedImage> render_run(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                                      const RenderOptions& options) {
  check_render_inputs(run_dir, options);
  const auto names = options.images.empty() ? available_images(run_dir) : options.images;
  std::filesystem::create_directories(out);
  std::vector<RenderedImage> done;
  for (const auto& name : names) {
    const auto start = std::chrono::steady_clock::now();
    const auto file = out / (name + ".png");
    if (name == "particles") particles_image(run_dir, file, options);
    if (name == "sequence") sequence_image(run_dir, file, options);
    if (name == "molten_mass") molten_mass_image(run_dir, file, options);
    if (name == "geometry") geometry_image(run_dir, file, options);
    if (name == "melt_fraction") melt_fraction_image(run_dir, file, options);
    done.push_back({name, file, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
  }
  return done;
}

}  // namespace meltsim::postprocess
