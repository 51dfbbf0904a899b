// The report images with VTK, off-screen (needs an X display: display.hpp).
#include <meltsim/postprocess/render.hpp>

#include "run_folder.hpp"

#include <vtkActor.h>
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
#include <vtkPNGWriter.h>
#include <vtkPen.h>
#include <vtkPlot.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSphereSource.h>
#include <vtkTable.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>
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

// The window's pixels to OUT/NAME.png, written beside it and renamed.
void write_png(vtkRenderWindow* window, const std::filesystem::path& file) {
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  auto tmp = file;
  tmp += ".tmp";
  vtkNew<vtkPNGWriter> png;
  png->SetFileName(tmp.string().c_str());
  png->SetInputConnection(grab->GetOutputPort());
  png->Write();
  std::error_code ec;
  if (png->GetErrorCode() != 0 || (std::filesystem::rename(tmp, file, ec), ec)) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write " + file.string());
  }
}

void particles_image(const std::filesystem::path& run_dir, const std::filesystem::path& file, const RenderOptions& o) {
  const auto snap = detail::last_particle_snapshot(run_dir);
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(snap.file.string().c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  auto* kelvin = poly->GetPointData()->GetArray("temperature");
  auto* diameter = poly->GetPointData()->GetArray("diameter");
  if (!kelvin || !diameter || poly->GetNumberOfPoints() == 0)
    throw RenderInputError(snap.file.string() + ": no particles with 'temperature' and 'diameter'");
  // degC for the scalar bar
  vtkNew<vtkDoubleArray> celsius;
  celsius->SetName("temperature_degC");
  celsius->SetNumberOfTuples(poly->GetNumberOfPoints());
  double lo = 1e300, hi = -1e300;
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    const double t = kelvin->GetTuple1(i) - kCelsius;
    celsius->SetValue(i, t), lo = std::min(lo, t), hi = std::max(hi, t);
  }
  if (hi - lo < 0.1) lo -= 0.5, hi += 0.5;  // a uniform bed still gets a readable bar
  poly->GetPointData()->AddArray(celsius);

  vtkNew<vtkSphereSource> sphere;  // diameter 1: scaled by each particle's diameter
  sphere->SetRadius(0.5);
  sphere->SetThetaResolution(16);
  sphere->SetPhiResolution(12);
  vtkNew<vtkLookupTable> lut;  // blue (cold) to red (hot)
  lut->SetHueRange(0.667, 0.0);
  lut->SetTableRange(lo, hi);
  lut->Build();
  vtkNew<vtkGlyph3DMapper> glyphs;
  glyphs->SetInputData(poly);
  glyphs->SetSourceConnection(sphere->GetOutputPort());
  glyphs->SetScaleArray("diameter");
  glyphs->SetScaleModeToScaleByMagnitude();
  glyphs->SetScalarModeToUsePointFieldData();
  glyphs->SelectColorArray("temperature_degC");
  glyphs->SetLookupTable(lut);
  glyphs->SetScalarRange(lo, hi);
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

  vtkNew<vtkScalarBarActor> bar;
  bar->SetLookupTable(lut);
  bar->SetTitle("surface T [degC]");
  bar->SetNumberOfLabels(5);
  bar->SetLabelFormat("%.1f");
  bar->SetPosition(0.84, 0.1);
  bar->SetWidth(0.1);
  bar->SetHeight(0.8);
  bar->UnconstrainedFontSizeOn();
  for (auto* t : {bar->GetTitleTextProperty(), bar->GetLabelTextProperty()})
    t->SetColor(0, 0, 0), t->ItalicOff(), t->BoldOff(), t->SetFontSize(std::max(12, o.height / 45));

  vtkNew<vtkTextActor> caption;
  char text[200];
  if (std::isfinite(snap.time))
    std::snprintf(text, sizeof text, "t = %.3f s, %lld particles", snap.time, (long long)poly->GetNumberOfPoints());
  else
    std::snprintf(text, sizeof text, "%s, %lld particles", snap.file.filename().c_str(), (long long)poly->GetNumberOfPoints());
  caption->SetInput(text);
  caption->GetTextProperty()->SetColor(0, 0, 0);
  caption->GetTextProperty()->SetFontSize(std::max(12, o.height / 40));
  caption->SetPosition(10, 10);

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(1, 1, 1);
  renderer->AddActor(particles);
  renderer->AddActor(box);
  renderer->AddActor2D(bar);
  renderer->AddActor2D(caption);
  // the front view (looking along +y, z up), turned by the options
  double b[6];
  poly->GetBounds(b);
  const double c[3] = {0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5])};
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(c);
  camera->SetPosition(c[0], c[1] - 1.0, c[2]);
  camera->SetViewUp(0, 0, 1);
  camera->Azimuth(o.azimuth);
  camera->Elevation(o.elevation);
  camera->OrthogonalizeViewUp();
  renderer->ResetCamera();
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(o.width, o.height);
  window->AddRenderer(renderer);
  write_png(window, file);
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
  vtkNew<vtkDoubleArray> ct, cm, cz;
  ct->SetName("time [s]");
  cm->SetName("molten mass (molten_mass_percent)");
  cz->SetName("Eq. 28 (zeta_eq28_percent)");
  for (std::size_t i = 0; i < t.size(); ++i) ct->InsertNextValue(t[i]), cm->InsertNextValue(molten[i]), cz->InsertNextValue(zeta[i]);
  m.table->AddColumn(ct);
  m.table->AddColumn(cm);
  m.table->AddColumn(cz);
  m.view->GetRenderer()->SetBackground(1, 1, 1);
  m.view->GetRenderWindow()->SetOffScreenRendering(1);
  m.view->GetRenderWindow()->SetSize(o.width, o.height);
  m.view->GetScene()->AddItem(m.chart);
  const unsigned char colours[2][3] = {{200, 30, 30}, {30, 60, 200}};
  for (int k = 0; k < 2; ++k) {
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
  write_png(m.view->GetRenderWindow(), file);
}
}  // namespace

const std::vector<std::string>& image_names() {
  static const std::vector<std::string> names{"particles", "molten_mass"};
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
  const auto& names = options.images.empty() ? image_names() : options.images;
  for (const auto& name : names) {
    if (name == "particles") detail::last_particle_snapshot(run_dir);
    if (name == "molten_mass") detail::read_timeseries(run_dir);
  }
}

std::vector<RenderedImage> render_run(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                                      const RenderOptions& options) {
  check_render_inputs(run_dir, options);
  const auto& names = options.images.empty() ? image_names() : options.images;
  std::filesystem::create_directories(out);
  std::vector<RenderedImage> done;
  for (const auto& name : names) {
    const auto start = std::chrono::steady_clock::now();
    const auto file = out / (name + ".png");
    if (name == "particles") particles_image(run_dir, file, options);
    if (name == "molten_mass") molten_mass_image(run_dir, file, options);
    done.push_back({name, file, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()});
  }
  return done;
}

}  // namespace meltsim::postprocess
