#pragma once
// Which cells and faces of the Grid take part in the flow, and how they neighbour each other:
// the six domain sides (no-slip wall, slip wall or periodic), the solid cells (masked parts), and
// the look-ups with periodic wrap that every flow kernel shares. On a periodic axis d the last
// face (index n_d) is the same face as the first one: it is never "open", its value is a copy.
#include <meltsim/solver/fluid/grid.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace meltsim::solver::fluid {

enum class SideKind {
  wall,      // no-slip, moving tangentially with Side::velocity
  slip,      // no flow through, no shear (symmetry plane; the "empty" sides of a quasi-2D case)
  periodic,  // the flow leaves here and enters at the opposite side (both sides must say so)
};

struct Side {
  SideKind kind = SideKind::wall;
  geometry::Vec3 velocity = geometry::Vec3::Zero();  // m/s, a wall's own velocity (normal part ignored)
};

// Sides in the order x-low, x-high, y-low, y-high, z-low, z-high: sides[2 d + (high ? 1 : 0)].
struct DomainBoundary {
  std::array<Side, 6> sides{};
  bool periodic(int d) const { return sides[2 * d].kind == SideKind::periodic; }
  // Throws std::invalid_argument when only one side of an axis is periodic.
  void validate() const;
};

class FlowTopology {
 public:
  // Throws std::invalid_argument for an empty grid or an inconsistent boundary.
  FlowTopology(const Grid& grid, const DomainBoundary& boundary);

  const Grid& grid() const { return grid_; }
  const DomainBoundary& boundary() const { return boundary_; }
  bool periodic(int d) const { return periodic_[d]; }
  std::size_t faces(int d) const { return face_count_[d]; }

  // Marks solid cells (1 = inside a solid part) and so the open faces. Lists are kept at full
  // capacity, so calling this again (a moving part) does not allocate.
  void set_solid(const std::vector<std::uint8_t>& solid);
  bool solid(std::size_t cell) const { return solid_[cell] != 0; }
  const std::vector<std::uint8_t>& solid_flags() const { return solid_; }
  // A face is open when the cells on both sides exist and are fluid; only open faces carry flow.
  bool open(int d, std::size_t face) const { return open_[d][face] != 0; }
  const std::vector<int>& open_faces(int d) const { return open_list_[d]; }
  const std::vector<int>& fluid_cells() const { return fluid_list_; }
  // Connected regions of fluid cells (through open faces): a pocket the solids cut off must
  // balance its own volume sources. component(c) for fluid cells (-1 in solid ones), 0..components()-1.
  int component(std::size_t cell) const { return component_[cell]; }
  int components() const { return components_; }

  // Position i on axis d moved by s cells: wrapped on a periodic axis, -1 outside the domain.
  int step_cell(int d, int i, int s) const {
    const int n = cells_[d];
    i += s;
    if (periodic_[d]) return i < 0 ? i + n : (i >= n ? i - n : i);
    return (i < 0 || i >= n) ? -1 : i;
  }
  // Flat index of the cell next to (i,j,k) along d (s = -1 or +1), -1 outside.
  long cell_neighbor(int i, int j, int k, int d, int s) const {
    std::array<int, 3> c{i, j, k};
    c[d] = step_cell(d, c[d], s);
    return c[d] < 0 ? -1 : long(grid_.index(c[0], c[1], c[2]));
  }
  // The cells below (lo) and above (hi) face (d; i,j,k) along d, -1 outside the domain.
  void face_cells(int d, int i, int j, int k, long& lo, long& hi) const {
    std::array<int, 3> c{i, j, k};
    const int id = c[d];
    c[d] = step_cell(d, id, -1);
    lo = c[d] < 0 ? -1 : long(grid_.index(c[0], c[1], c[2]));
    c[d] = id < cells_[d] ? id : (periodic_[d] ? 0 : -1);
    hi = c[d] < 0 ? -1 : long(grid_.index(c[0], c[1], c[2]));
  }
  // The d-face one step along e from the d-face at ijk (wrapped; -1 outside the domain).
  long face_neighbor(int d, std::array<int, 3> ijk, int e, int s) const {
    const auto n = grid_.face_counts(d);
    ijk[e] += s;
    if (periodic_[e]) {
      const int m = e == d ? n[e] - 1 : n[e];  // the alias last face is the first one
      ijk[e] = ijk[e] < 0 ? ijk[e] + m : (ijk[e] >= m ? ijk[e] - m : ijk[e]);
    } else if (ijk[e] < 0 || ijk[e] >= n[e]) {
      return -1;
    }
    return long(grid_.face_index(d, ijk[0], ijk[1], ijk[2]));
  }
  // Face of cell (i,j,k) on its low (s = -1) or high (s = +1) side along d, periodic alias mapped.
  std::size_t cell_face(int d, int i, int j, int k, int s) const {
    std::array<int, 3> c{i, j, k};
    if (s > 0) c[d] = (c[d] + 1 == cells_[d] && periodic_[d]) ? 0 : c[d] + 1;
    return grid_.face_index(d, c[0], c[1], c[2]);
  }
  // (i,j,k) of face f of direction d.
  std::array<int, 3> face_ijk(int d, std::size_t f) const {
    const auto n = grid_.face_counts(d);
    const std::size_t n0 = std::size_t(n[0]), n01 = n0 * std::size_t(n[1]);
    return {int(f % n0), int((f / n0) % std::size_t(n[1])), int(f / n01)};
  }
  // The same look-ups as tables, built once (they depend on the grid and the sides only), for
  // the kernels that visit every cell or face: no index arithmetic in their loops. Slot 2 d + 0
  // is the low side along d, 2 d + 1 the high side.
  const std::array<int, 6>& cell_neighbors(std::size_t c) const { return cell_nbr_[c]; }  // -1 outside
  const std::array<int, 6>& cell_faces(std::size_t c) const { return cell_faces_[c]; }
  int face_lo(int d, std::size_t f) const { return face_lo_[d][f]; }  // -1 outside
  int face_hi(int d, std::size_t f) const { return face_hi_[d][f]; }
  bool alias(int d, std::size_t f) const { return alias_[d][f] != 0; }  // the periodic copy face
  // Copies the first face onto the alias last face of periodic axes (after a face field changed).
  void copy_periodic(std::array<std::vector<double>, 3>& face_field) const;

 private:
  Grid grid_;
  DomainBoundary boundary_;
  std::array<bool, 3> periodic_{};
  std::array<int, 3> cells_{};  // nx, ny, nz
  std::array<std::size_t, 3> face_count_{};
  std::vector<std::array<int, 6>> cell_nbr_, cell_faces_;
  std::array<std::vector<int>, 3> face_lo_, face_hi_;
  std::array<std::vector<std::uint8_t>, 3> alias_;
  std::vector<std::uint8_t> solid_;
  std::array<std::vector<std::uint8_t>, 3> open_;
  std::array<std::vector<int>, 3> open_list_;
  std::vector<int> fluid_list_;
  std::vector<int> component_, queue_;
  int components_ = 0;
};

}  // namespace meltsim::solver::fluid
