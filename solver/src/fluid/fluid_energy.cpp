#include <meltsim/solver/fluid/fluid_energy.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <cmath>

namespace meltsim::solver::fluid {

FluidEnergy::FluidEnergy(const Grid& grid, const FluidProperties& props, double initial_temperature,
                         double reference_temperature)
    : grid_(grid), props_(props), t_ref_(reference_temperature) {
  T_.assign(grid.cells(), initial_temperature);
  room_.assign(grid.cells(), 0.0);
  melt_.assign(grid.cells(), 0.0);
  dH_.assign(grid.cells(), 0.0);
}

void FluidEnergy::advect(const std::array<std::vector<double>, 3>& phi, const std::vector<double>& alpha, double dt) {
  const Grid& g = grid_;
  const double cl = props_.melt_density * props_.melt_heat_capacity, cg = props_.gas_density * props_.gas_heat_capacity;
  dMelt_.assign(T_.size(), 0.0);
  dRoom_.assign(T_.size(), 0.0);
  dOut_.assign(T_.size(), 0.0);
  std::fill(dH_.begin(), dH_.end(), 0.0);
  // Each interior face once: f(d, lower cell, upper cell, volume through it in dt, upwind >0: lower)
  const auto faces = [&](auto&& f) {
    for (int d = 0; d < 3; ++d) {
      const auto n = g.face_counts(d);
      for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
          for (int i = 0; i < n[0]; ++i) {
            const int at[3] = {i, j, k};
            if (at[d] == 0 || at[d] == n[d] - 1) continue;  // the grid's sides: no flow through them
            const double F = phi[d][g.face_index(d, i, j, k)] * dt;
            if (F == 0) continue;
            int lo[3] = {i, j, k};
            --lo[d];
            f(g.index(lo[0], lo[1], lo[2]), g.index(i, j, k), F);
          }
    }
  };
  // The flow's time step counts whole cells, but a cell holds only its room (open and between the
  // particles): where the upwind fluxes would take out more than that, the heat they carry is
  // scaled down to the content (the volumes are the flow's). The same heat arrives downstream.
  faces([&](std::size_t a, std::size_t b, double F) { dOut_[F > 0 ? a : b] += std::abs(F); });
  faces([&](std::size_t a, std::size_t b, double F) {
    const std::size_t up = F > 0 ? a : b, down = F > 0 ? b : a;
    const double v = std::abs(F), melt = v * std::clamp(alpha[up], 0.0, 1.0);
    const double limit = dOut_[up] > room_[up] ? std::max(room_[up], 0.0) / dOut_[up] : 1.0;
    const double heat = limit * (melt * cl + (v - melt) * cg) * (T_[up] - t_ref_);
    dMelt_[up] -= melt, dMelt_[down] += melt;
    dRoom_[up] -= v, dRoom_[down] += v;
    dH_[up] -= heat, dH_[down] += heat;
  });
  for (std::size_t c = 0; c < T_.size(); ++c) {
    if (dRoom_[c] == 0 && dH_[c] == 0) continue;
    const double H = capacity(c) * (T_[c] - t_ref_) + dH_[c];
    room_[c] += dRoom_[c];
    melt_[c] = std::max(0.0, melt_[c] + dMelt_[c]);
    const double C = capacity(c);
    if (C > 0) T_[c] = t_ref_ + H / C;
  }
}

double FluidEnergy::stored() const {
  double e = 0;
  for (std::size_t c = 0; c < T_.size(); ++c) e += capacity(c) * (T_[c] - t_ref_);
  return e;
}

double FluidEnergy::balance_error() const {
  const auto& b = books_;
  const double in = initial_ + b.walls + b.particles + b.drag + b.melt_in - b.melt_out + b.displaced;
  const double scale = std::abs(initial_) + std::abs(b.walls) + std::abs(b.particles) + std::abs(b.drag) +
                       std::abs(b.melt_in) + std::abs(b.melt_out) + std::abs(b.displaced);
  return std::abs(stored() - in) / std::max(scale, 1e-300);
}

void FluidEnergy::change_melt(std::size_t c, double volume, double heat) {
  const double gas_before = gas(c);
  melt_[c] = std::max(0.0, melt_[c] + volume);
  const double dgas = gas(c) - gas_before;  // the gas that came or went with it, at T_c
  books_.displaced += dgas * props_.gas_density * props_.gas_heat_capacity * (T_[c] - t_ref_);
  const double C = capacity(c);
  const double H = (C - volume * props_.melt_density * props_.melt_heat_capacity) * (T_[c] - t_ref_) + heat;
  if (C > 0) T_[c] = t_ref_ + H / C;
}

void FluidEnergy::set_contents(const std::vector<double>& room, const std::vector<double>& melt_volume) {
  const bool first = !started_;
  for (std::size_t c = 0; c < T_.size(); ++c) {
    const double before = capacity(c);
    room_[c] = room[c], melt_[c] = melt_volume[c];
    // the temperature stays: what the room change brought or took is booked as displaced
    if (!first) books_.displaced += (capacity(c) - before) * (T_[c] - t_ref_);
  }
  if (first) initial_ = stored(), started_ = true;
}

void FluidEnergy::add_melt(std::size_t c, double volume) {
  const double heat = volume * props_.melt_density * props_.melt_heat_capacity * (props_.melt_temperature - t_ref_);
  change_melt(c, volume, heat);
  books_.melt_in += heat;
}

void FluidEnergy::move_melt(std::size_t from, std::size_t to, double volume) {
  const double heat = volume * props_.melt_density * props_.melt_heat_capacity * (T_[from] - t_ref_);
  change_melt(from, -volume, -heat);
  change_melt(to, volume, heat);
}

void FluidEnergy::remove_melt(std::size_t c, double volume) {
  const double heat = volume * props_.melt_density * props_.melt_heat_capacity * (T_[c] - t_ref_);
  change_melt(c, -volume, -heat);
  books_.melt_out += heat;
}

void FluidEnergy::add_heat(std::size_t c, double joules) {
  const double C = capacity(c);
  if (!(C > 0)) return;  // a cell without fluid: the caller puts particles' heat only where there is some
  books_.particles += joules;
  T_[c] += joules / C;
}

void FluidEnergy::add_drag_heat(std::size_t c, double joules) {
  const double C = capacity(c);
  if (!(C > 0)) return;
  books_.drag += joules;
  T_[c] += joules / C;
}

double FluidEnergy::conductivity(std::size_t c) const {
  const double a = room_[c] > 0 ? std::clamp(melt_[c] / room_[c], 0.0, 1.0) : 0.0;
  return a * props_.melt_conductivity + (1 - a) * props_.gas_conductivity;
}

void FluidEnergy::conduct(double dt, const std::vector<int>& wall_of, const std::vector<double>& wall_temperature,
                          const std::array<int, 6>& boundary_wall) {
  const Grid& g = grid_;
  const double h = g.h;
  const std::size_t cells = T_.size();
  const auto wall_T = [&](int w) { return w >= 0 ? wall_temperature[std::size_t(w)] : std::nan(""); };
  // The conductances do not change over the sub-steps: each face's (W/K, to the +d neighbour, 0
  // where that is closed or outside), each cell's to the walls it touches (sum G, sum G T_wall) and
  // its 1 / capacity (0: closed), found once.
  for (auto& G : face_G_) G.assign(cells, 0.0);
  wall_G_.assign(cells, 0.0), wall_GT_.assign(cells, 0.0), wall_heat_.assign(cells, 0.0), inv_C_.assign(cells, 0.0);
  // The explicit limit: a cell's new temperature is a weighted mean of the old ones (no overshoot)
  // while step <= C / (sum of its conductances); half of that of the most tightly coupled cell.
  double limit = 1e300;
  const std::ptrdiff_t stride[3] = {1, g.nx, std::ptrdiff_t(g.nx) * g.ny};
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.index(i, j, k);
        if (room_[c] <= 0) continue;
        const double kc = conductivity(c);
        inv_C_[c] = 1 / capacity(c);
        const int n[3] = {g.nx, g.ny, g.nz};
        for (int d = 0; d < 3; ++d)
          for (int side : {-1, 1}) {
            int q[3] = {i, j, k};
            q[d] += side;
            double tw = std::nan("");
            if (q[d] < 0 || q[d] >= n[d]) {
              tw = wall_T(boundary_wall[2 * d + (side > 0)]);
            } else {
              const std::size_t m = g.index(q[0], q[1], q[2]);
              if (room_[m] > 0) {
                // cell to cell, each face once (from the lower cell): harmonic mean conductivity
                if (side > 0) {
                  const double km = conductivity(m);
                  face_G_[d][c] = 2 * kc * km / (kc + km) * h;
                }
                continue;
              }
              tw = wall_T(wall_of[m]);
            }
            if (std::isnan(tw)) continue;  // adiabatic
            wall_G_[c] += 2 * kc * h, wall_GT_[c] += 2 * kc * h * tw;  // the wall half a cell away
          }
        // the faces to the lower neighbours were found with those (earlier) cells
        double G = wall_G_[c];
        const int at[3] = {i, j, k};
        for (int d = 0; d < 3; ++d) G += face_G_[d][c] + (at[d] > 0 ? face_G_[d][c - stride[d]] : 0.0);
        if (G > 0) limit = std::min(limit, 1 / (G * inv_C_[c]));
      }
  const int sub = std::max(1, int(std::ceil(dt / (0.5 * limit))));
  const double step = dt / sub;
  next_T_.resize(cells);
  // Each cell gathers its six faces' flows (the same products from either side, so what one cell
  // gains its neighbour loses exactly) and its walls', from the last sub-step's temperatures into
  // the next's: the cells are independent, one barrier a sub-step.
#pragma omp parallel if (cells * std::size_t(sub) > 16384)
  for (int s = 0; s < sub; ++s) {
    const double* T = s % 2 ? next_T_.data() : T_.data();
    double* out = s % 2 ? T_.data() : next_T_.data();
#pragma omp for schedule(static)
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j) {
        const std::size_t row = g.index(0, j, k);
        for (int i = 0; i < g.nx; ++i) {
          const std::size_t c = row + std::size_t(i);
          double flow = 0;
          const int at[3] = {i, j, k}, n[3] = {g.nx, g.ny, g.nz};
          for (int d = 0; d < 3; ++d) {
            if (at[d] + 1 < n[d]) flow += face_G_[d][c] * (T[c + stride[d]] - T[c]) * step;
            if (at[d] > 0) flow -= face_G_[d][c - stride[d]] * (T[c] - T[c - stride[d]]) * step;
          }
          const double from_walls = (wall_GT_[c] - wall_G_[c] * T[c]) * step;
          wall_heat_[c] += from_walls;
          out[c] = T[c] + (flow + from_walls) * inv_C_[c];  // closed cells: unchanged
        }
      }
  }
  if (sub % 2) T_.swap(next_T_);
  // The walls' heat summed in cell order: the books do not depend on the thread count.
  for (std::size_t c = 0; c < cells; ++c) books_.walls += wall_heat_[c];
}

void FluidEnergy::checkpoint(StateArchive& ar) {
  ar.array("temperature", T_), ar.array("room", room_), ar.array("melt", melt_), ar.array("dH", dH_);
  ar.array("dMelt", dMelt_), ar.array("dRoom", dRoom_), ar.array("dOut", dOut_);
  ar.value("initial", initial_), ar.value("started", started_);
  auto& b = books_;
  ar.value("walls", b.walls), ar.value("particles", b.particles), ar.value("melt_in", b.melt_in);
  ar.value("melt_out", b.melt_out), ar.value("displaced", b.displaced), ar.value("drag", b.drag);
  if (ar.loading() && T_.size() != grid_.cells()) throw std::runtime_error("checkpoint: the fluid energy has another grid");
}

}  // namespace meltsim::solver::fluid
