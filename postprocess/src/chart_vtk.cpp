// x-y charts with VTK, off-screen (needs an X display: display.hpp).
#include <meltsim/postprocess/chart.hpp>

#include "vtk_write.hpp"

#include <vtkAxis.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPlot.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkStringArray.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>

namespace meltsim::postprocess {

void write_chart_png(const Chart& c, const std::filesystem::path& file) {
  vtkNew<vtkContextView> view;
  vtkNew<vtkChartXY> chart;
  view->GetRenderer()->SetBackground(1, 1, 1);
  view->GetRenderWindow()->SetOffScreenRendering(1);
  view->GetRenderWindow()->SetSize(c.width, c.height);
  view->GetScene()->AddItem(chart);
  // A palette that stays apart in print; more series than colours repeat them.
  const unsigned char colours[][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40},
                                      {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {127, 127, 127}};
  std::vector<vtkSmartPointer<vtkTable>> tables;  // the plots keep pointers to their tables
  for (std::size_t k = 0; k < c.series.size(); ++k) {
    const auto& s = c.series[k];
    auto table = vtkSmartPointer<vtkTable>::New();
    vtkNew<vtkDoubleArray> x, y;
    x->SetName(c.x_title.c_str());
    y->SetName(s.name.empty() ? c.y_title.c_str() : s.name.c_str());
    for (std::size_t i = 0; i < s.x.size(); ++i) x->InsertNextValue(s.x[i]), y->InsertNextValue(s.y[i]);
    table->AddColumn(x);
    table->AddColumn(y);
    tables.push_back(table);
    vtkPlot* line = chart->AddPlot(s.points_only ? vtkChart::POINTS : vtkChart::LINE);
    line->SetInputData(table, 0, 1);
    const auto* rgb = colours[k % std::size(colours)];
    line->SetColor(rgb[0], rgb[1], rgb[2], 255);
    line->SetWidth(2.0);
    if (auto* points = vtkPlotPoints::SafeDownCast(line)) points->SetMarkerStyle(vtkPlotPoints::CIRCLE), points->SetMarkerSize(8);
  }
  vtkAxis* bottom = chart->GetAxis(vtkAxis::BOTTOM);
  vtkAxis* left = chart->GetAxis(vtkAxis::LEFT);
  bottom->SetTitle(c.x_title);
  left->SetTitle(c.y_title);
  // Fixed ranges with a margin: markers at the ends of the data stay inside the plot.
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& s : c.series)
    for (std::size_t i = 0; i < s.x.size(); ++i)
      lo[0] = std::min(lo[0], s.x[i]), hi[0] = std::max(hi[0], s.x[i]), lo[1] = std::min(lo[1], s.y[i]),
      hi[1] = std::max(hi[1], s.y[i]);
  for (int a = 0; a < 2; ++a) {
    if (lo[a] > hi[a]) lo[a] = 0, hi[a] = 1;  // no data: an empty chart with its titles
    const double pad = hi[a] > lo[a] ? 0.06 * (hi[a] - lo[a]) : std::max(0.5, 0.1 * std::abs(lo[a]));
    vtkAxis* axis = a == 0 ? bottom : left;
    axis->SetBehavior(vtkAxis::FIXED);
    axis->SetRange(lo[a] - pad, hi[a] + pad);
  }
  if (!c.x_labels.empty()) {
    vtkNew<vtkDoubleArray> at;
    vtkNew<vtkStringArray> labels;
    for (std::size_t k = 0; k < c.x_labels.size(); ++k) at->InsertNextValue(double(k)), labels->InsertNextValue(c.x_labels[k]);
    bottom->SetCustomTickPositions(at, labels);
    bottom->SetRange(-0.5, double(c.x_labels.size()) - 0.5);
  }
  chart->SetShowLegend(c.series.size() > 1);
  chart->SetTitle(c.title);
  const int font = std::max(12, c.height / 45);
  for (vtkAxis* a : {bottom, left}) a->GetTitleProperties()->SetFontSize(font), a->GetLabelProperties()->SetFontSize(font);
  chart->GetTitleProperties()->SetFontSize(font + 2);

  detail::write_window_png(view->GetRenderWindow(), file);
}

}  // namespace meltsim::postprocess
