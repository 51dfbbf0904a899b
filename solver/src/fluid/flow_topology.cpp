#include <meltsim/solver/fluid/flow_topology.hpp>

#include <stdexcept>
#include <string>

namespace meltsim::solver::fluid {

void DomainBoundary::validate() const {
  static const char* axis = "xyz";
  for (int d = 0; d < 3; ++d) {
    const bool lo = sides[2 * d].kind == SideKind::periodic, hi = sides[2 * d + 1].kind == SideKind::periodic;
    if (lo != hi)
      throw std::invalid_argument(std::string("fluid boundary: the ") + axis[d] +
                                  " axis is periodic on one side only; set both sides periodic");
  }
}

FlowTopology::FlowTopology(const Grid& grid, const DomainBoundary& boundary)
    : grid_(grid), boundary_(boundary) {
  if (grid.nx < 1 || grid.ny < 1 || grid.nz < 1 || !(grid.h > 0))
    throw std::invalid_argument("fluid grid: needs at least one cell and a cell size > 0");
  boundary.validate();
  for (int d = 0; d < 3; ++d) {
    periodic_[d] = boundary.periodic(d);
    cells_[d] = d == 0 ? grid.nx : d == 1 ? grid.ny : grid.nz;
    const auto n = grid.face_counts(d);
    face_count_[d] = std::size_t(n[0]) * n[1] * n[2];
    open_[d].assign(face_count_[d], 0);
    open_list_[d].reserve(face_count_[d]);
  }
  cell_nbr_.resize(grid.cells());
  cell_faces_.resize(grid.cells());
  for (int k = 0; k < grid.nz; ++k)
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i) {
        const std::size_t c = grid.index(i, j, k);
        for (int d = 0; d < 3; ++d)
          for (int s = 0; s < 2; ++s) {
            cell_nbr_[c][2 * d + s] = int(cell_neighbor(i, j, k, d, s ? 1 : -1));
            cell_faces_[c][2 * d + s] = int(cell_face(d, i, j, k, s ? 1 : -1));
          }
      }
  for (int d = 0; d < 3; ++d) {
    face_lo_[d].resize(face_count_[d]);
    face_hi_[d].resize(face_count_[d]);
    alias_[d].resize(face_count_[d]);
    for (std::size_t f = 0; f < face_count_[d]; ++f) {
      const auto ijk = face_ijk(d, f);
      long lo, hi;
      face_cells(d, ijk[0], ijk[1], ijk[2], lo, hi);
      face_lo_[d][f] = int(lo), face_hi_[d][f] = int(hi);
      alias_[d][f] = periodic_[d] && ijk[d] == grid.face_counts(d)[d] - 1;
    }
  }
  fluid_list_.reserve(grid.cells());
  component_.assign(grid.cells(), -1);
  queue_.reserve(grid.cells());
  set_solid(std::vector<std::uint8_t>(grid.cells(), 0));
}

void FlowTopology::set_solid(const std::vector<std::uint8_t>& solid) {
  if (solid.size() != grid_.cells())
    throw std::invalid_argument("fluid solid mask: size " + std::to_string(solid.size()) +
                                " does not match the grid's " + std::to_string(grid_.cells()) + " cells");
  solid_ = solid;
  fluid_list_.clear();
  for (std::size_t c = 0; c < solid_.size(); ++c)
    if (!solid_[c]) fluid_list_.push_back(int(c));
  for (int d = 0; d < 3; ++d) {
    const auto n = grid_.face_counts(d);
    open_list_[d].clear();
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::array<int, 3> c{i, j, k};
          const std::size_t f = grid_.face_index(d, i, j, k);
          long lo, hi;
          face_cells(d, i, j, k, lo, hi);
          const bool alias = periodic_[d] && c[d] == n[d] - 1;
          const bool is_open = !alias && lo >= 0 && hi >= 0 && !solid_[lo] && !solid_[hi];
          open_[d][f] = is_open;
          if (is_open) open_list_[d].push_back(int(f));
        }
  }
  // Connected regions: flood fill through open faces.
  std::fill(component_.begin(), component_.end(), -1);
  components_ = 0;
  for (int start : fluid_list_) {
    if (component_[start] >= 0) continue;
    queue_.clear();
    queue_.push_back(start);
    component_[start] = components_;
    for (std::size_t q = 0; q < queue_.size(); ++q) {
      const auto [i, j, k] = grid_.ijk(std::size_t(queue_[q]));
      for (int d = 0; d < 3; ++d)
        for (int s = -1; s <= 1; s += 2) {
          if (!open_[d][cell_face(d, i, j, k, s)]) continue;
          const long n = cell_neighbor(i, j, k, d, s);
          if (n >= 0 && component_[n] < 0) component_[n] = components_, queue_.push_back(int(n));
        }
    }
    ++components_;
  }
}

void FlowTopology::copy_periodic(std::array<std::vector<double>, 3>& u) const {
  for (int d = 0; d < 3; ++d) {
    if (!periodic_[d]) continue;
    const auto n = grid_.face_counts(d);
    const int a = d == 0 ? n[1] : n[0], b = d == 2 ? n[1] : n[2];
    for (int q = 0; q < b; ++q)
      for (int p = 0; p < a; ++p) {
        std::array<int, 3> first{0, 0, 0};
        const int o1 = d == 0 ? 1 : 0, o2 = d == 2 ? 1 : 2;
        first[o1] = p, first[o2] = q;
        std::array<int, 3> last = first;
        last[d] = n[d] - 1;
        u[d][grid_.face_index(d, last[0], last[1], last[2])] =
            u[d][grid_.face_index(d, first[0], first[1], first[2])];
      }
  }
}

}  // namespace meltsim::solver::fluid
