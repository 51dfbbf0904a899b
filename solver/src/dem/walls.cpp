#include <meltsim/solver/dem/walls.hpp>

#include <algorithm>
#include <cmath>

namespace meltsim::solver::dem {

std::size_t Walls::add_plane(const std::string& name, int axis, double position, int sign, double temperature) {
  WallPart w;
  w.name = name;
  w.axis = axis;
  w.position = position;
  w.sign = sign;
  w.temperature = temperature;
  parts_.push_back(std::move(w));
  return parts_.size() - 1;
}

std::size_t Walls::add_mesh(const std::string& name, const geometry::TriangleMesh& body_mesh, RigidMotion motion,
                            double temperature, double bin_size) {
  WallPart w;
  w.name = name;
  w.motion = motion;
  w.temperature = temperature;
  w.mesh = std::make_unique<MeshWall>(body_mesh, bin_size);
  parts_.push_back(std::move(w));
  return parts_.size() - 1;
}

void Walls::attach(Particles& p, int history_per_contact, double skin) {
  history_ = history_per_contact;
  skin_ = skin;
  keys_.assign(p.size() * kSlots, -1.0);
  history_values_.assign(p.size() * kSlots * std::max(history_, 1), 0.0);
  p.attach(&keys_, kSlots);
  p.attach(&history_values_, kSlots * std::max(history_, 1));
  std::uint32_t max_id = 0;
  for (auto id : p.id) max_id = std::max(max_id, id);
  candidates_.assign(parts_.size(), std::vector<Candidates>(max_id + 1));
}

void Walls::move(double dt, const std::vector<WallLoad>& loads) {
  for (std::size_t w = 0; w < parts_.size(); ++w) {
    const Vec3 load = w < loads.size() ? Vec3(loads[w].fx, loads[w].fy, loads[w].fz) : Vec3::Zero();
    parts_[w].motion.advance(dt, load);
  }
}

// The history slot of the contact `key` of particle i: the one it had, else a free one (zeroed).
double* Walls::slot_for(std::size_t i, double key, int touched[kSlots], int& used) {
  double* keys = &keys_[i * kSlots];
  const int stride = std::max(history_, 1);
  double* hist = &history_values_[(i * kSlots) * stride];
  for (int s = 0; s < kSlots; ++s)
    if (keys[s] == key) {
      touched[s] = 1;
      ++used;
      return hist + s * stride;
    }
  for (int s = 0; s < kSlots; ++s)
    if (keys[s] < 0 && !touched[s]) {
      keys[s] = key;
      touched[s] = 1;
      ++used;
      std::fill(hist + s * stride, hist + (s + 1) * stride, 0.0);
      return hist + s * stride;
    }
  return nullptr;  // more simultaneous wall contacts than slots: this one goes without history
}

void Walls::contacts(const Particles& p, std::vector<WallContact>& out) {
  out.clear();
  out_ = &out;
  const int stride = std::max(history_, 1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    int touched[kSlots] = {0};
    int used = 0;
    const std::size_t first = out.size();
    for (std::size_t w = 0; w < parts_.size(); ++w) {
      const WallPart& part = parts_[w];
      if (part.is_plane()) {
        const double c = part.axis == 0 ? p.x[i] : part.axis == 1 ? p.y[i] : p.z[i];
        const double gap = part.sign * (c - part.position);
        const double overlap = p.radius[i] - gap;
        if (overlap <= 0) continue;
        double n[3] = {0, 0, 0};
        n[part.axis] = part.sign;
        out.push_back({std::uint32_t(i), std::uint32_t(w), 0, n[0], n[1], n[2], overlap, 0, 0, 0, 0, 0, 0, nullptr});
      } else {
        mesh_contacts(w, p, i);
      }
    }
    // History: keyed by wall and feature (the triangle for meshes); exact in a double below 2^53.
    for (std::size_t k = first; k < out.size(); ++k) {
      WallContact& c = out[k];
      c.history = slot_for(i, double(c.wall) * 4294967296.0 + double(c.feature), touched, used);
      if (!c.history) {
        scratch_hist_.assign(stride, 0.0);
        c.history = scratch_hist_.data();
      }
    }
    // Contacts that ended forget their history.
    double* keys = &keys_[i * kSlots];
    for (int s = 0; s < kSlots; ++s)
      if (!touched[s] && keys[s] >= 0) {
        keys[s] = -1;
        double* h = &history_values_[(i * kSlots + s) * stride];
        std::fill(h, h + stride, 0.0);
      }
  }
}

void Walls::mesh_contacts(std::size_t w, const Particles& p, std::size_t i) {
  WallPart& part = parts_[w];
  const Vec3 world(p.x[i], p.y[i], p.z[i]);
  const Vec3 body = part.motion.to_body(world);
  const double r = p.radius[i];
  const auto& box = part.mesh->bounds();
  const double reach = r + skin_;
  if ((body.array() < box.lo.array() - reach).any() || (body.array() > box.hi.array() + reach).any()) return;
  Candidates& c = candidates_[w][p.id[i]];
  if ((body - c.at).squaredNorm() > 0.25 * skin_ * skin_) {
    c.triangles.clear();
    part.mesh->candidates(body, reach, c.triangles);
    c.at = body;
  }
  if (c.triangles.empty()) return;
  found_.clear();
  part.mesh->contacts(body, r, c.triangles, found_);
  const Vec3 spin = part.motion.angular_velocity();
  for (const auto& m : found_) {
    const Vec3 n = part.motion.to_world_direction(m.normal);
    const Vec3 point = part.motion.to_world(m.point);
    const Vec3 v = part.motion.velocity_at(point);
    out_->push_back({std::uint32_t(i), std::uint32_t(w), m.triangle, n.x(), n.y(), n.z(), m.overlap, v.x(), v.y(),
                     v.z(), spin.x(), spin.y(), spin.z(), nullptr});
  }
}

}  // namespace meltsim::solver::dem
