#include <meltsim/solver/fluid/grid.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace meltsim::solver::fluid {

Grid Grid::covering(const geometry::Aabb& box, double h) {
  if (!(h > 0)) throw std::invalid_argument("fluid cell size must be > 0");
  Grid g;
  g.h = h;
  const geometry::Vec3 ext = box.size();
  g.nx = std::max(1, int(std::ceil(ext.x() / h - 1e-9)));
  g.ny = std::max(1, int(std::ceil(ext.y() / h - 1e-9)));
  g.nz = std::max(1, int(std::ceil(ext.z() / h - 1e-9)));
  const geometry::Vec3 span = h * geometry::Vec3(g.nx, g.ny, g.nz);
  g.origin = box.lo - 0.5 * (span - ext);
  return g;
}

bool Grid::locate(const geometry::Vec3& p, int& i, int& j, int& k) const {
  const geometry::Vec3 q = (p - origin) / h;
  if (!(q.x() >= 0 && q.y() >= 0 && q.z() >= 0)) return false;  // NaN is outside too
  i = int(q.x()), j = int(q.y()), k = int(q.z());
  return i < nx && j < ny && k < nz;
}

}  // namespace meltsim::solver::fluid
