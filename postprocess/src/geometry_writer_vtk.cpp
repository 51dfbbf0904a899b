#include <meltsim/postprocess/geometry_writer.hpp>

#include "vtk_write.hpp"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>


namespace meltsim::postprocess {

void write_geometry_vtp(const std::filesystem::path& file, const geometry::GeometryModel& model) {
  std::vector<NamedMesh> meshes;
  for (const auto& part : model.parts) meshes.push_back({part.name, part.mesh});
  write_meshes_vtp(file, meshes, false);
}

void write_meshes_vtp(const std::filesystem::path& file, const std::vector<NamedMesh>& meshes, bool float_points) {
  vtkNew<vtkPoints> points;
  if (float_points) points->SetDataTypeToFloat();
  else points->SetDataTypeToDouble();
  vtkNew<vtkCellArray> triangles;
  vtkNew<vtkIntArray> part;
  part->SetName("part");
  vtkNew<vtkStringArray> names;
  names->SetName("part_names");
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const auto& mesh = meshes[i].mesh;
    const vtkIdType offset = points->GetNumberOfPoints();
    for (const auto& v : mesh.vertices) points->InsertNextPoint(v.x(), v.y(), v.z());
    for (const auto& t : mesh.triangles) {
      const vtkIdType ids[3] = {offset + t[0], offset + t[1], offset + t[2]};
      triangles->InsertNextCell(3, ids);
      part->InsertNextValue(static_cast<int>(i));
    }
    names->InsertNextValue(meshes[i].name);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(triangles);
  poly->GetCellData()->AddArray(part);
  poly->GetFieldData()->AddArray(names);

  detail::write_polydata_atomically(file, poly);
}

}  // namespace meltsim::postprocess
