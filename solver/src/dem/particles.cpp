#include <meltsim/solver/dem/particles.hpp>
#include <meltsim/solver/dem/permute.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <numbers>
#include <stdexcept>

namespace meltsim::solver::dem {

namespace {
template <class V>
std::size_t compact(V& v, const std::vector<std::uint8_t>& remove, int stride) {
  std::size_t w = 0;
  for (std::size_t i = 0; i < remove.size(); ++i) {
    if (remove[i]) continue;
    for (int s = 0; s < stride; ++s) v[w * stride + s] = v[i * stride + s];
    ++w;
  }
  v.resize(w * stride);
  return w;
}
}  // namespace

std::array<Particles::Array*, Particles::kDoubles> Particles::doubles() {
  return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &pvx, &pvy, &pvz, &pwx, &pwy, &pwz,
          &radius, &mass, &inv_mass, &inv_inertia, &temperature, &heat, &drag_rate, &fext_x, &fext_y, &fext_z, &drag_loss,
          &fluid_vx, &fluid_vy, &fluid_vz, &drag_jx, &drag_jy, &drag_jz};
}

void Particles::checkpoint(StateArchive& ar) {
  static const char* const names[kDoubles] = {
      "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "fx", "fy", "fz", "tx", "ty", "tz", "pvx", "pvy", "pvz",
      "pwx", "pwy", "pwz", "radius", "mass", "inv_mass", "inv_inertia", "temperature", "heat", "drag_rate", "fext_x",
      "fext_y", "fext_z", "drag_loss", "fluid_vx", "fluid_vy", "fluid_vz", "drag_jx", "drag_jy", "drag_jz"};
  const auto arrays = doubles();
  for (int k = 0; k < kDoubles; ++k) ar.array(names[k], *arrays[k]);
  ar.array("id", id);
  ar.value("density", density);
  ar.value("next_id", next_id_);
  for (int k = 0; k < kDoubles; ++k)
    if (arrays[k]->size() != id.size()) throw std::runtime_error(std::string("checkpoint: particle array ") + names[k] + " has another length than the ids");
}

void Particles::reserve(std::size_t n) {
  for (auto* v : doubles()) v->reserve(n);
  id.reserve(n);
}

std::size_t Particles::add(double px, double py, double pz, double r, double ux, double uy, double uz) {
  if (!attached_.empty() || !followers_.empty())
    throw std::logic_error("Particles::add after modules attached their arrays");
  x.push_back(px), y.push_back(py), z.push_back(pz);
  vx.push_back(ux), vy.push_back(uy), vz.push_back(uz);
  for (auto* v : {&wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &pwx, &pwy, &pwz}) v->push_back(0.0);
  pvx.push_back(ux), pvy.push_back(uy), pvz.push_back(uz);
  radius.push_back(0), mass.push_back(0), inv_mass.push_back(0), inv_inertia.push_back(0);
  temperature.push_back(293.15), heat.push_back(0);
  drag_rate.push_back(0), fext_x.push_back(0), fext_y.push_back(0), fext_z.push_back(0), drag_loss.push_back(0);
  fluid_vx.push_back(0), fluid_vy.push_back(0), fluid_vz.push_back(0);
  drag_jx.push_back(0), drag_jy.push_back(0), drag_jz.push_back(0);
  set_radius(size() - 1, r);
  id.push_back(next_id_++);
  return size() - 1;
}

double Particles::solid_mass_of(double r) const { return density * 4.0 / 3.0 * std::numbers::pi * r * r * r; }

double Particles::solid_mass_total() const {
  double m = 0;
  for (std::size_t i = 0; i < size(); ++i) m += solid_mass(i);
  return m;
}

void Particles::set_radius(std::size_t i, double r) {
  radius[i] = r;
  // Below r_i the density scaled by (r_i / r)^2: the mass, and with it the Rayleigh time, in
  // proportion to r.
  const double scale = r < inertial_radius ? inertial_radius * inertial_radius / (r * r) : 1.0;
  mass[i] = inertia_factor * scale * solid_mass_of(r);
  inv_mass[i] = 1.0 / mass[i];
  inv_inertia[i] = 1.0 / inertia(i);
}

void Particles::clear_forces() {
  std::fill(fx.begin(), fx.end(), 0.0), std::fill(fy.begin(), fy.end(), 0.0), std::fill(fz.begin(), fz.end(), 0.0);
  std::fill(tx.begin(), tx.end(), 0.0), std::fill(ty.begin(), ty.end(), 0.0), std::fill(tz.begin(), tz.end(), 0.0);
}

void Particles::attach(LineVector<double>* array, int stride) { attached_.push_back({array, nullptr, stride}); }
void Particles::attach(LineVector<std::uint32_t>* array, int stride) { attached_.push_back({nullptr, array, stride}); }

void Particles::detach(const void* array) {
  std::erase_if(attached_, [&](const Attached& a) { return a.doubles == array || a.words == array; });
}


void Particles::permute(const std::vector<std::uint32_t>& order) {
  for (auto* f : followers_) f->permute(order);
  for (auto* v : doubles()) permute_in_place(*v, 1, order, held_, placed_);
  permute_in_place(id, 1, order, held_words_, placed_);
  for (auto& a : attached_) {
    if (a.doubles) permute_in_place(*a.doubles, std::size_t(a.stride), order, held_, placed_);
    else permute_in_place(*a.words, std::size_t(a.stride), order, held_words_, placed_);
  }
}

std::size_t Particles::remove(const std::vector<std::uint8_t>& flags) {
  const std::size_t before = size();
  for (auto* f : followers_) f->remove(flags);
  for (auto* v : doubles()) compact(*v, flags, 1);
  compact(id, flags, 1);
  for (const auto& a : attached_) a.doubles ? compact(*a.doubles, flags, a.stride) : compact(*a.words, flags, a.stride);
  return before - size();
}

}  // namespace meltsim::solver::dem
