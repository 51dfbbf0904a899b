#include <meltsim/postprocess/run_writer.hpp>
#include <meltsim/solver/fluid/fluid_system.hpp>

#include "vtk_write.hpp"

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkUnsignedCharArray.h>

namespace meltsim::postprocess {

void write_fluid_vti(const std::filesystem::path& file, const solver::fluid::FluidSystem& fluid) {
  const auto& g = fluid.grid();
  vtkNew<vtkImageData> image;
  image->SetOrigin(g.origin.x(), g.origin.y(), g.origin.z());
  image->SetSpacing(g.h, g.h, g.h);
  image->SetDimensions(g.nx + 1, g.ny + 1, g.nz + 1);  // points: the cells are the fluid cells
  const auto n = vtkIdType(g.cells());
  vtkNew<vtkDoubleArray> alpha, volume, eps;
  vtkNew<vtkFloatArray> open;
  vtkNew<vtkUnsignedCharArray> outlet;
  alpha->SetName("alpha_melt");        // melt volume / open room of the cell
  volume->SetName("melt_volume");      // m^3
  eps->SetName("void_fraction");       // 1 - the particles' share of the open room
  open->SetName("open_fraction");      // not inside a wall part
  outlet->SetName("outlet");
  for (auto* a : {static_cast<vtkDataArray*>(alpha), static_cast<vtkDataArray*>(volume), static_cast<vtkDataArray*>(eps),
                  static_cast<vtkDataArray*>(open), static_cast<vtkDataArray*>(outlet)})
    a->SetNumberOfTuples(n);
  const auto& m = fluid.melt();
  for (vtkIdType c = 0; c < n; ++c) {  // VTK's cell order is x fastest, as the grid's
    alpha->SetValue(c, m.alpha(std::size_t(c)));
    volume->SetValue(c, m.volume()[c]);
    eps->SetValue(c, fluid.void_fraction()[c]);
    open->SetValue(c, fluid.open_fraction()[c]);
    outlet->SetValue(c, fluid.outlet()[c]);
  }
  for (auto* a : {static_cast<vtkDataArray*>(alpha), static_cast<vtkDataArray*>(volume), static_cast<vtkDataArray*>(eps),
                  static_cast<vtkDataArray*>(open), static_cast<vtkDataArray*>(outlet)})
    image->GetCellData()->AddArray(a);
  detail::write_imagedata_atomically(file, image);
}

}  // namespace meltsim::postprocess
