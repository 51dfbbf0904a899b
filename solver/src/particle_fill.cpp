#include <meltsim/solver/particle_fill.hpp>
#include <meltsim/solver/scene.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <unistd.h>

namespace meltsim::solver {

using geometry::Vec3;
using nlohmann::json;

namespace {

// Draws diameters from the scene's distribution: a value, {mean, std, min, max} (truncated normal)
// or {table: [[d, mass fraction], ...]} (classes drawn by number, i.e. mass fraction / d^3).
class DiameterDistribution {
 public:
  explicit DiameterDistribution(const json& d) {
    if (d.is_number()) {
      fixed_ = d.get<double>();
    } else if (d.contains("mean")) {
      mean_ = d["mean"], std_ = d.value("std", 0.0);
      lo_ = d.value("min", std::max(mean_ - 3 * std_, 0.1 * mean_));
      hi_ = d.value("max", mean_ + 3 * std_);
      if (lo_ > hi_) throw SceneError("particles.diameter.min", "is larger than max");
    } else {
      std::vector<double> weights;
      for (std::size_t k = 0; k < d["table"].size(); ++k) {
        const auto& row = d["table"][k];
        const std::string key = "particles.diameter.table[" + std::to_string(k) + "]";
        if (!row[0].is_number() || !row[1].is_number()) throw SceneError(key, "expected [diameter in m, mass fraction]");
        const double dk = row[0], w = row[1];
        if (!(dk > 0) || !(w >= 0)) throw SceneError(key, "expected a diameter > 0 and a mass fraction >= 0");
        classes_.push_back(dk);
        weights.push_back(w / (dk * dk * dk));
      }
      if (std::all_of(weights.begin(), weights.end(), [](double w) { return w == 0; }))
        throw SceneError("particles.diameter.table", "all mass fractions are 0");
      table_ = std::discrete_distribution<std::size_t>(weights.begin(), weights.end());
    }
  }
  double operator()(std::mt19937_64& rng) {
    if (fixed_ > 0) return fixed_;
    if (!classes_.empty()) return classes_[table_(rng)];
    if (std_ == 0) return mean_;
    std::normal_distribution<double> n(mean_, std_);
    for (;;) {
      const double v = n(rng);
      if (v >= lo_ && v <= hi_) return v;
    }
  }
  double largest() const {
    if (fixed_ > 0) return fixed_;
    if (!classes_.empty()) return *std::max_element(classes_.begin(), classes_.end());
    return std_ == 0 ? mean_ : hi_;
  }
  double smallest() const {
    if (fixed_ > 0) return fixed_;
    if (!classes_.empty()) return *std::min_element(classes_.begin(), classes_.end());
    return std_ == 0 ? mean_ : lo_;
  }

 private:
  double fixed_ = 0, mean_ = 0, std_ = 0, lo_ = 0, hi_ = 0;
  std::vector<double> classes_;
  std::discrete_distribution<std::size_t> table_;
};

double sphere_mass(double density, double d) { return density * std::numbers::pi / 6 * d * d * d; }

std::string mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g mm", m * 1e3);
  return buf;
}

// The machine's memory, for refusing what cannot fit before allocating it.
double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 1e15;  // unknown: let the allocation decide
}

// A lower bound of what `count` things of `bytes_each` take; refused (naming `key`) beyond the
// machine's memory, so a typo of a few zeros ends with a message instead of the OOM killer.
void check_fits(const std::string& key, double count, double bytes_each, const std::string& what) {
  const double need = count * bytes_each, have = physical_memory_bytes();
  if (need <= have) return;
  char buf[200];
  std::snprintf(buf, sizeof buf, "%.4g %s need at least %.3g GB of memory; this machine has %.3g GB", count,
                what.c_str(), need / 1e9, have / 1e9);
  throw SceneError(key, buf);
}

// Per particle: Particles' ~42 arrays of doubles and their re-sort scratch (neighbour lists,
// contacts and shells come on top), so the bound is low and the refusal certain.
constexpr double kParticleBytes = 2 * 42 * sizeof(double);

}  // namespace

double largest_diameter(const json& d) { return DiameterDistribution(d).largest(); }
double smallest_diameter(const json& d) { return DiameterDistribution(d).smallest(); }

dem::Particles make_particles(const json& spec, double density, const FillRegion& region) {
  dem::Particles p;
  p.density = density;
  const Vec3 v0(spec["velocity"][0].get<double>(), spec["velocity"][1].get<double>(), spec["velocity"][2].get<double>());
  if (spec.contains("list")) {
    const auto& list = spec["list"];
    p.reserve(list.size());
    const double d_default = spec["diameter"].is_number() ? spec["diameter"].get<double>() : largest_diameter(spec["diameter"]);
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto& e = list[k];
      const std::string key = "particles.list[" + std::to_string(k) + "]";
      const Vec3 x(e["position"][0].get<double>(), e["position"][1].get<double>(), e["position"][2].get<double>());
      const double r = 0.5 * e.value("diameter", d_default);
      const auto& d = region.domain.empty() ? region.box : region.domain;
      if ((x.array() < d.lo.array()).any() || (x.array() > d.hi.array()).any())
        throw SceneError(key + ".position", "outside the domain");
      if (region.clearance && region.clearance(x) < 0) throw SceneError(key + ".position", "inside a wall");
      p.add(x.x(), x.y(), x.z(), r, e["velocity"][0], e["velocity"][1], e["velocity"][2]);
      p.temperature.back() = e.value("temperature", spec.value("temperature", 293.15));
    }
    return p;
  }
  if (!spec.contains("fill")) return p;
  const json& fill = spec["fill"];
  DiameterDistribution dist(spec["diameter"]);
  std::mt19937_64 rng(spec["seed"].get<std::uint64_t>());
  geometry::Aabb box = region.box;
  if (fill.contains("region")) {
    box = geometry::Aabb{};
    for (int c = 0; c < 2; ++c)
      box.expand(Vec3(fill["region"][c][0].get<double>(), fill["region"][c][1].get<double>(), fill["region"][c][2].get<double>()));
  }
  // Diameters first (the count follows from the mass), largest first for placement.
  std::vector<double> diameters;
  if (fill.contains("count")) {
    const std::size_t n = fill["count"];
    check_fits("particles.fill.count", double(n), kParticleBytes, "particles");
    for (std::size_t k = 0; k < n; ++k) diameters.push_back(dist(rng));
  } else {
    const double target = fill["mass"];
    const double n_estimate = target / sphere_mass(density, dist.smallest());
    check_fits("particles.fill.mass", n_estimate, kParticleBytes, "particles (of the smallest diameter)");
    double mass = 0;
    while (mass < target * (1 - 1e-12)) {
      const double d = dist(rng);
      // stop at the particle that brings the mass closest to the target
      if (mass + sphere_mass(density, d) - target > target - mass && !diameters.empty()) break;
      diameters.push_back(d);
      mass += sphere_mass(density, d);
    }
  }
  // Lattice of spacing 1.05 d_max, points in random order; a point takes a particle if it is
  // clear of the walls by its radius.
  const double spacing = 1.05 * dist.largest();
  const Vec3 size = box.size();
  // Every site is generated before any is taken: a large region of small granules must fit too
  // (and its counts an int).
  const double sites_wanted = std::max(1.0, std::floor(size.x() / spacing)) * std::max(1.0, std::floor(size.y() / spacing)) *
                              std::max(1.0, std::floor(size.z() / spacing));
  check_fits(fill.contains("region") ? "particles.fill.region" : "particles.fill", sites_wanted, sizeof(Vec3),
             "lattice sites of " + mm(spacing) + " in the fill region");
  if (sites_wanted > 2e9) throw SceneError("particles.fill", "too many lattice sites in the fill region; give a smaller region");
  const int nx = int(std::floor((size.x() - spacing) / spacing)) + 1, ny = int(std::floor((size.y() - spacing) / spacing)) + 1,
            nz = int(std::floor((size.z() - spacing) / spacing)) + 1;
  std::vector<Vec3> sites;
  if (nx > 0 && ny > 0 && nz > 0) {
    const Vec3 origin = box.lo + Vec3::Constant(0.5 * spacing) +
                        0.5 * Vec3(size.x() - spacing * nx, size.y() - spacing * ny, size.z() - spacing * nz);
    // fill from the bottom up: sites ordered by layer, shuffled within a layer
    for (int k = 0; k < nz; ++k) {
      const std::size_t first = sites.size();
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) sites.push_back(origin + spacing * Vec3(i, j, k));
      std::shuffle(sites.begin() + first, sites.end(), rng);
    }
  }
  p.reserve(diameters.size());
  std::uniform_real_distribution<double> jitter(-1, 1);
  std::size_t placed = 0;
  for (const Vec3& s : sites) {
    if (placed == diameters.size()) break;
    const double r = 0.5 * diameters[placed];
    const double room = 0.5 * spacing - r;  // the sphere may move this far and stay in its lattice cell
    const Vec3 x = s + 0.9 * room * Vec3(jitter(rng), jitter(rng), jitter(rng));
    if (region.clearance && region.clearance(x) < r) continue;
    p.add(x.x(), x.y(), x.z(), r, v0.x(), v0.y(), v0.z());
    ++placed;
  }
  if (placed < diameters.size())
    throw SceneError("particles.fill", std::to_string(diameters.size()) + " particles of up to " + mm(dist.largest()) +
                                           " do not fit in the fill region (room for " + std::to_string(placed) +
                                           "); give a larger region or fewer particles");
  std::fill(p.temperature.begin(), p.temperature.end(), spec.value("temperature", 293.15));
  return p;
}

}  // namespace meltsim::solver
