// The mesh parts of a run for ParaView: all of them in their body frame (geometry.vtp) and one
// part in a given pose (the per-snapshot files parts.pvd lists).
#include <meltsim/postprocess/geometry_writer.hpp>
#include <meltsim/postprocess/run_writer.hpp>

#include "vtk_write.hpp"

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>

namespace meltsim::postprocess {

namespace {
// Appends a part's triangles to points/triangles, its vertices mapped by T (body -> world).
void append(const geometry::TriangleMesh& mesh, const Eigen::Matrix4d& T, vtkPoints* points, vtkCellArray* triangles) {
  const vtkIdType offset = points->GetNumberOfPoints();
  for (const auto& v : mesh.vertices) {
    const Eigen::Vector3d w = T.block<3, 3>(0, 0) * v + T.block<3, 1>(0, 3);
    points->InsertNextPoint(w.x(), w.y(), w.z());
  }
  for (const auto& t : mesh.triangles) {
    const vtkIdType ids[3] = {offset + t[0], offset + t[1], offset + t[2]};
    triangles->InsertNextCell(3, ids);
  }
}
}  // namespace

void write_parts_vtp(const std::filesystem::path& file, const std::vector<solver::PartGeometry>& parts) {
  std::vector<NamedMesh> meshes;
  for (const auto& part : parts) meshes.push_back({part.name, part.mesh});
  write_meshes_vtp(file, meshes, true);  // micrometres are enough for a picture of the walls
}

void write_part_vtp(const std::filesystem::path& file, const solver::PartGeometry& part, const Eigen::Matrix4d& T) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  vtkNew<vtkCellArray> triangles;
  append(part.mesh, T, points, triangles);
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(triangles);
  vtkNew<vtkStringArray> name;
  name->SetName("part_name");
  name->InsertNextValue(part.name);
  vtkNew<vtkDoubleArray> transform;  // body -> world, row by row: the pose without re-reading points
  transform->SetName("transform");
  transform->SetNumberOfComponents(16);
  double row_major[16];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) row_major[4 * r + c] = T(r, c);
  transform->InsertNextTuple(row_major);
  poly->GetFieldData()->AddArray(name);
  poly->GetFieldData()->AddArray(transform);
  detail::write_polydata_atomically(file, poly);
}

}  // namespace meltsim::postprocess
