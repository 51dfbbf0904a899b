#include <meltsim/postprocess/run_writer.hpp>

#include "vtk_write.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnsignedIntArray.h>


namespace meltsim::postprocess {

void write_particles_vtp(const std::filesystem::path& file, const solver::Snapshot& s) {
  const auto& p = *s.particles;
  const auto n = vtkIdType(p.size());
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  vtkNew<vtkCellArray> verts;
  vtkNew<vtkDoubleArray> velocity, diameter, temperature, temperature_mean;
  vtkNew<vtkUnsignedIntArray> id;
  velocity->SetName("velocity");
  velocity->SetNumberOfComponents(3);
  velocity->SetNumberOfTuples(n);
  diameter->SetName("diameter");
  diameter->SetNumberOfTuples(n);
  temperature->SetName("temperature");  // K, at the surface (what contacts see)
  temperature->SetNumberOfTuples(n);
  temperature_mean->SetName("temperature_mean");  // K, mass-weighted over the shells
  temperature_mean->SetNumberOfTuples(n);
  id->SetName("id");
  id->SetNumberOfTuples(n);
  for (vtkIdType i = 0; i < n; ++i) {
    points->SetPoint(i, p.x[i], p.y[i], p.z[i]);
    velocity->SetTuple3(i, p.vx[i], p.vy[i], p.vz[i]);
    diameter->SetValue(i, 2 * p.radius[i]);
    temperature->SetValue(i, p.temperature[i]);
    temperature_mean->SetValue(i, std::size_t(i) < s.temperature_mean_K.size() ? s.temperature_mean_K[i] : p.temperature[i]);
    id->SetValue(i, p.id[i]);
    verts->InsertNextCell(1, &i);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetVerts(verts);
  for (vtkDataArray* a : {static_cast<vtkDataArray*>(velocity), static_cast<vtkDataArray*>(diameter),
                          static_cast<vtkDataArray*>(temperature), static_cast<vtkDataArray*>(temperature_mean),
                          static_cast<vtkDataArray*>(id)})
    poly->GetPointData()->AddArray(a);
  detail::write_polydata_atomically(file, poly);
}

}  // namespace meltsim::postprocess
