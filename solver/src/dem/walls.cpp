#include <meltsim/solver/dem/walls.hpp>
#include <meltsim/solver/state_archive.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <bit>
#include <limits>
#include <stdexcept>

namespace meltsim::solver::dem {

namespace {
void check_room(std::size_t parts, const std::string& name) {
  if (parts >= Walls::kMaxParts)
    throw std::invalid_argument("wall '" + name + "': a scene has at most " + std::to_string(Walls::kMaxParts) + " wall parts");
}
}  // namespace

std::size_t Walls::add_plane(const std::string& name, int axis, double position, int sign, double temperature) {
  check_room(parts_.size(), name);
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
  check_room(parts_.size(), name);
  if (body_mesh.triangles.size() >= (std::size_t(1) << kFeatureBits))
    throw std::invalid_argument("wall '" + name + "': " + std::to_string(body_mesh.triangles.size()) +
                                " triangles, more than a wall part can have (2^26 - 1)");
  WallPart w;
  w.name = name;
  w.motion = motion;
  w.temperature = temperature;
  w.mesh = std::make_unique<MeshWall>(body_mesh, bin_size);
  parts_.push_back(std::move(w));
  return parts_.size() - 1;
}

void Walls::set_exact_surface(std::size_t part, std::unique_ptr<ExactSurface> surface) {
  WallPart& w = parts_.at(part);
  if (!w.mesh) throw std::invalid_argument("wall '" + w.name + "': an exact surface needs a mesh part");
  const auto first = std::uint32_t(w.mesh->triangles());
  if (std::size_t(first) + surface->features() >= (std::size_t(1) << kFeatureBits))
    throw std::invalid_argument("wall '" + w.name + "': too many triangles and features for its contact keys");
  surface->number_features_from(first);
  w.exact = std::move(surface);
}

void Walls::attach(Particles& p, int history_per_contact, double skin) {
  history_ = history_per_contact;
  skin_ = skin;
  keys_.assign(p.size() * kSlots, kFree);
  seen_.assign(p.size() * kSlots, 0);
  history_values_.assign(p.size() * kSlots * std::max(history_, 1), 0.0);
  p.attach(&keys_, kSlots);
  p.attach(&seen_, kSlots);
  p.attach(&history_values_, kSlots * std::max(history_, 1));
  stale_ = true;  // the near lists are made at the first step
  // Per mesh part (planes need none) and particle, its candidates' slot: none until refresh()
  // lists the particle near the part.
  for (auto& c : slot_) p.detach(&c);
  slot_.assign(parts_.size(), {});  // not resized again: the particles hold pointers to these
  candidates_.assign(parts_.size(), {});
  check_.assign(parts_.size(), {});
  free_slots_.assign(parts_.size(), {});
  for (std::size_t w = 0; w < parts_.size(); ++w)
    if (!parts_[w].is_plane()) {
      slot_[w].assign(p.size(), kNoSlot);
      p.attach(&slot_[w], 1);
    }
}

std::uint32_t Walls::take_slot(std::size_t w) {
  std::uint32_t s;
  if (!free_slots_[w].empty()) {
    s = free_slots_[w].back();
    free_slots_[w].pop_back();
  } else {  // the pool grows (by doubling its capacity: rarely once the bed has settled)
    s = std::uint32_t(check_[w].size() / kCheck);
    check_[w].resize(check_[w].size() + kCheck);
    candidates_[w].resize(candidates_[w].size() + kWords);
    // refresh()'s lists of slots grow with the pool's room, not slot by slot
    const std::size_t room = check_[w].capacity() / kCheck;
    free_slots_[w].reserve(room);
    if (slot_held_.capacity() < room) slot_held_.reserve(room);
  }
  unfound(w, s);
  return s;
}

double Walls::keep(std::uint32_t* slots, const std::vector<std::uint32_t>& triangles,
                   const std::vector<double>& distance, std::vector<std::uint32_t>& order) {
  const std::size_t n = triangles.size();
  order.resize(n);
  std::iota(order.begin(), order.end(), 0u);
  double left_out = std::numeric_limits<double>::infinity();
  if (n > std::size_t(kCandidates)) {
    const auto nearer = [&](std::uint32_t a, std::uint32_t b) {
      return distance[a] != distance[b] ? distance[a] < distance[b] : triangles[a] < triangles[b];
    };
    std::nth_element(order.begin(), order.begin() + kCandidates, order.end(), nearer);
    for (std::size_t k = kCandidates; k < n; ++k) left_out = std::min(left_out, distance[order[k]]);
    order.resize(kCandidates);
  }
  // In triangle order, whatever the grid's order from where they were found: the narrow phase then
  // meets the touching ones in the same order, and a particle's contacts do not depend on when its
  // candidates were last found.
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return triangles[a] < triangles[b]; });
  slots[0] = std::uint32_t(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double exact = distance[order[k]];
    float d = float(exact);
    if (double(d) > exact) d = std::nextafter(d, 0.0f);  // rounded down: never drops a triangle that may touch
    slots[1 + 2 * k] = triangles[order[k]];
    slots[2 + 2 * k] = std::bit_cast<std::uint32_t>(d);
  }
  return left_out;
}

void Walls::unfound(std::size_t w, std::uint32_t slot) {
  double* c = &check_[w][std::size_t(slot) * kCheck];
  c[0] = c[1] = c[2] = 1e300;  // never found: the first test refreshes
  c[3] = c[4] = 0;
  candidates_[w][std::size_t(slot) * kWords] = 0;
}

void Walls::checkpoint(StateArchive& ar, const Particles& p) {
  if (ar.loading()) remeshed_.clear();
  std::vector<std::size_t> remeshed;  // their indices: the history keys below hold the index
  for (std::size_t w = 0; w < parts_.size(); ++w) {
    const auto scope = ar.scope("part" + std::to_string(w));
    std::string name = parts_[w].name;
    ar.text("name", name);
    if (name != parts_[w].name) throw std::runtime_error("checkpoint: wall " + std::to_string(w) + " is '" + name + "', the scene's is '" + parts_[w].name + "'");
    parts_[w].motion.checkpoint(ar);
    if (parts_[w].is_plane() || candidates_.size() <= w) continue;
    std::uint64_t fingerprint = parts_[w].mesh->fingerprint();
    const bool known = !ar.loading() || ar.has("mesh_fingerprint");
    if (known) ar.value("mesh_fingerprint", fingerprint);
    const bool same_mesh = known && fingerprint == parts_[w].mesh->fingerprint();
    // candidates per particle id: where they were found and the triangles, in one array each
    std::vector<Vec3> at;
    std::vector<double> refresh;
    std::vector<std::uint32_t> counts, triangles;
    if (!ar.loading()) {
      std::uint32_t ids = 0;
      for (const std::uint32_t id : p.id) ids = std::max(ids, id + 1);
      at.assign(ids, Vec3::Constant(1e300));  // by id (the particles that are left)
      refresh.assign(ids, 0.0);
      counts.assign(ids, 0);
      std::vector<std::size_t> index_of(ids, p.size());
      for (std::size_t i = 0; i < p.size(); ++i) {
        const std::uint32_t slot = slot_[w][i];
        if (slot == kNoSlot) continue;  // never found (as far as a restored run needs to know)
        const double* k = &check_[w][std::size_t(slot) * kCheck];
        at[p.id[i]] = Vec3(k[0], k[1], k[2]);
        refresh[p.id[i]] = k[4];
        index_of[p.id[i]] = i;
      }
      for (std::uint32_t id = 0; id < ids; ++id) {
        if (index_of[id] == p.size()) continue;
        const std::uint32_t* slots = &candidates_[w][std::size_t(slot_[w][index_of[id]]) * kWords];
        counts[id] = slots[0];
        for (std::uint32_t k = 0; k < slots[0]; ++k) triangles.push_back(slots[1 + 2 * k]);
      }
    }
    ar.array_of<double>("candidates_at", at, 3);
    ar.array("candidates_count", counts);
    ar.array("candidates", triangles);
    // Checkpoints before the refresh distance kept the triangles within r + skin / 2 and refound
    // them after skin / 2.
    if (!ar.loading() || ar.has("candidates_refresh")) ar.array("candidates_refresh", refresh);
    else refresh.assign(at.size(), 0.5 * skin_);
    if (!ar.loading()) continue;
    slot_[w].assign(p.size(), kNoSlot);
    check_[w].clear(), candidates_[w].clear(), free_slots_[w].clear();
    if (!same_mesh) {
      // Other triangles: the candidates are found anew at each particle's first test, and the
      // history of this part's contacts (keyed by triangle id) is cleared below.
      remeshed_.push_back(parts_[w].name), remeshed.push_back(w);
      continue;
    }
    if (refresh.size() != at.size() || at.size() != counts.size())
      throw std::runtime_error("checkpoint: wall candidates do not match");
    std::vector<std::size_t> first(at.size() + 1, 0);  // by id: where its triangles start
    for (std::size_t id = 0; id < at.size(); ++id) first[id + 1] = first[id] + counts[id];
    if (first.back() > triangles.size()) throw std::runtime_error("checkpoint: wall candidates do not match");
    for (const std::uint32_t t : triangles)
      if (t >= parts_[w].mesh->triangles()) throw std::runtime_error("checkpoint: wall candidates do not match");
    std::vector<std::uint32_t> found, order;
    std::vector<double> distance;
    // The test's arrays in the particles' order, the clearance and distances computed anew (as at
    // the refresh); a checkpoint that kept more than kCandidates leaves the farthest out, as a refresh would.
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::uint32_t id = p.id[i];
      if (id >= at.size()) throw std::runtime_error("checkpoint: wall candidates do not match");
      const Vec3& a = at[id];
      if (a.x() >= 1e299 && counts[id] == 0) continue;  // never found: no slot until it is listed near
      const std::uint32_t slot = slot_[w][i] = take_slot(w);
      double* c = &check_[w][std::size_t(slot) * kCheck];
      c[0] = a.x(), c[1] = a.y(), c[2] = a.z(), c[4] = refresh[id];
      found.assign(triangles.begin() + std::ptrdiff_t(first[id]), triangles.begin() + std::ptrdiff_t(first[id + 1]));
      if (a.x() < 1e299) {
        c[3] = parts_[w].mesh->keep_within(a, std::numeric_limits<double>::infinity(), found, &distance);
      } else {
        c[3] = 0.0;
        distance.assign(found.size(), 0.0);  // never found: all may touch
      }
      const double left_out = keep(&candidates_[w][std::size_t(slot) * kWords], found, distance, order);
      if (left_out < std::numeric_limits<double>::infinity()) {
        const double reach_out = left_out - p.radius[i] * (1 + 1e-6);
        c[4] = reach_out > 0 ? std::min(c[4], reach_out) : kEveryStep;
      }
    }
  }
  {
    double step = double(step_);  // as a number, as before the slots had 32-bit keys
    ar.value("step", step);
    step_ = std::uint64_t(step);
  }
  if (!ar.loading() || ar.has("slot_keys")) {
    ar.array("slot_keys", keys_), ar.array("slot_seen", seen_), ar.array("history", history_values_);
    if (keys_.size() != p.size() * kSlots || seen_.size() != keys_.size() ||
        history_values_.size() != keys_.size() * std::size_t(std::max(history_, 1)))
      throw std::runtime_error("checkpoint: wall contact history does not fit " + std::to_string(kSlots) + " slots a particle");
  } else {
    load_slots_of_older_checkpoint(ar, p);
  }
  for (const std::size_t w : remeshed)
    for (std::uint32_t& key : keys_)
      if (key != kFree && key >> kFeatureBits == w) key = kFree;
  {
    double unslotted = double(contacts_without_history());
    if (!ar.loading() || ar.has("contacts_without_history")) ar.value("contacts_without_history", unslotted);
    if (ar.loading()) {
      for (auto& t : per_thread_) t.unslotted = 0;
      unslotted_before_ = std::size_t(unslotted);
    }
  }
  // The near lists are not kept: the next step lists the particles anew from where they are
  // (within skin / 2 of the last rebuild, so they stay within skin of there until the next one).
  // Those lists only leave out pairs that cannot touch, so the contacts are the same.
  if (ar.loading()) stale_ = true;
}

void Walls::refresh(const Particles& p) {
  near_.clear();
  pose_at_refresh_.resize(parts_.size());
  margin_.assign(parts_.size(), 0.0);
  for (std::size_t w = 0; w < parts_.size(); ++w) {
    pose_at_refresh_[w] = parts_[w].motion;
    // A moving part may move half a skin before the lists are made again (a ring at 3 rpm: some
    // 5 000 steps); a particle moves at most skin from here before then.
    if (!parts_[w].is_plane() && parts_[w].motion.moving()) margin_[w] = 0.5 * skin_;
  }
  reach_max_ = 0;
  for (const double r : p.radius) reach_max_ = std::max(reach_max_, r);
  // The free slots of each mesh part: those no particle holds (a removed particle's too).
  for (std::size_t w = 0; w < slot_.size(); ++w) {
    if (slot_[w].empty()) continue;
    slot_held_.assign(check_[w].size() / kCheck, 0);
    for (const std::uint32_t s : slot_[w])
      if (s != kNoSlot) slot_held_[s] = 1;
    free_slots_[w].clear();
    for (std::uint32_t s = 0; s < slot_held_.size(); ++s)
      if (!slot_held_[s]) free_slots_[w].push_back(s);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 world(p.x[i], p.y[i], p.z[i]);
    for (std::size_t w = 0; w < parts_.size(); ++w) {
      const WallPart& part = parts_[w];
      bool near = false;
      if (part.is_plane()) {
        const double c = part.axis == 0 ? p.x[i] : part.axis == 1 ? p.y[i] : p.z[i];
        near = part.sign * (c - part.position) < p.radius[i] + skin_;
      } else {
        near = part.mesh->any_within(part.motion.to_body(world), p.radius[i] + skin_ + margin_[w]);
        std::uint32_t& slot = slot_[w][i];
        if (near && slot == kNoSlot) slot = take_slot(w);
        if (!near && slot != kNoSlot) free_slots_[w].push_back(slot), slot = kNoSlot;
      }
      if (near) near_.push_back({std::uint32_t(i), std::uint32_t(w)});
    }
  }
  refreshed_for_ = p.size();
  stale_ = false;
}

double Walls::motion_since_refresh(std::size_t w) const {
  // How far a body-frame point has moved since the refresh: affine in the point, so largest at a
  // corner of the part's box grown by the reach of any listed particle, and by a skin more for
  // the way the particle moves.
  const WallPart& part = parts_[w];
  const auto& box = part.mesh->bounds();
  const Vec3 grow = Vec3::Constant(reach_max_ + margin_[w] + 2 * skin_);
  const Vec3 lo = box.lo - grow, hi = box.hi + grow;
  double worst = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 c(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
    worst = std::max(worst, (part.motion.to_body(pose_at_refresh_[w].to_world(c)) - c).norm());
  }
  return worst;
}

bool Walls::needs_refresh() const {
  if (stale_ || pose_at_refresh_.size() != parts_.size()) return true;
  for (std::size_t w = 0; w < parts_.size(); ++w)
    if (margin_[w] > 0 && motion_since_refresh(w) > margin_[w]) return true;
  return false;
}

void Walls::move(double dt, const std::vector<WallLoad>& loads) {
  for (std::size_t w = 0; w < parts_.size(); ++w) {
    const Vec3 load = w < loads.size() ? Vec3(loads[w].fx, loads[w].fy, loads[w].fz) : Vec3::Zero();
    parts_[w].motion.advance(dt, load);
  }
}

// The history slot of the contact `key` of particle i: the one it had if that contact was seen in
// the previous step, else a free or ended slot, zeroed.
void Walls::load_slots_of_older_checkpoint(StateArchive& ar, const Particles& p) {
  // Before 2026-12-22: 8 slots a particle, keys (wall * 2^32 + feature, -1 free) and steps as doubles.
  // The contacts alive at the checkpoint keep their history (the first kSlots of them).
  constexpr int kOld = 8;
  std::vector<double> keys, seen, history;
  ar.array("keys", keys), ar.array("seen", seen), ar.array("history", history);
  const std::size_t stride = std::size_t(std::max(history_, 1));
  if (keys.size() != p.size() * kOld || seen.size() != keys.size() || history.size() != keys.size() * stride)
    throw std::runtime_error("checkpoint: wall contact history does not fit 8 slots a particle");
  keys_.assign(p.size() * kSlots, kFree);
  seen_.assign(p.size() * kSlots, 0);
  history_values_.assign(p.size() * kSlots * stride, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    int to = 0;
    for (int s = 0; s < kOld && to < kSlots; ++s) {
      const std::size_t k = i * kOld + std::size_t(s);
      if (keys[k] < 0 || seen[k] < double(step_) - 1) continue;
      const double wall = std::floor(keys[k] / 4294967296.0);
      const std::size_t n = i * kSlots + std::size_t(to++);
      keys_[n] = std::uint32_t(wall) << kFeatureBits | std::uint32_t(keys[k] - wall * 4294967296.0);
      seen_[n] = std::uint32_t(std::uint64_t(seen[k]));
      std::copy_n(&history[k * stride], stride, &history_values_[n * stride]);
    }
  }
}

double* Walls::slot_for(std::size_t i, std::uint32_t key) {
  std::uint32_t* keys = &keys_[i * kSlots];
  std::uint32_t* seen = &seen_[i * kSlots];
  const int stride = std::max(history_, 1);
  double* hist = &history_values_[(i * kSlots) * stride];
  const std::uint32_t step = std::uint32_t(step_);
  int free = -1;
  for (int s = 0; s < kSlots; ++s) {
    const bool alive = keys[s] != kFree && std::uint32_t(step - seen[s]) <= 1;
    if (alive && keys[s] == key) {
      seen[s] = step;
      return hist + s * stride;
    }
    if (!alive && free < 0) free = s;
  }
  if (free < 0) return nullptr;  // more simultaneous wall contacts than slots: no history for this one
  keys[free] = key;
  seen[free] = step;
  std::fill(hist + free * stride, hist + (free + 1) * stride, 0.0);
  return hist + free * stride;
}

std::size_t Walls::contacts_without_history() const {
  std::size_t n = unslotted_before_;
  for (const auto& t : per_thread_) n += t.unslotted;
  return n;
}

void Walls::begin_step(const Particles& p, int threads) {
  step_ += 1;
  if (stale_ || refreshed_for_ != p.size()) refresh(p);
  // A smaller team keeps the others' buffers (and their counts): the next call may bring them back.
  if (per_thread_.size() < std::size_t(threads)) per_thread_.resize(threads);
  // Room for the contacts of one particle with one mesh (a few: faces, edges, corners around it)
  // on every thread, before a thread meets its first particle in a corner.
  for (auto& t : per_thread_) {
    if (t.found.capacity() < 16) t.found.reserve(16);
    if (t.near.capacity() < 32) t.near.reserve(32);
    if (t.query.capacity() < 256) t.query.reserve(256), t.distance.reserve(256), t.order.reserve(256);
    t.scratch.assign(std::max(history_, 1), 0.0);
  }
}

void Walls::plane_contact(const Particles& p, std::size_t i, std::size_t w, std::vector<WallContact>& out) const {
  const WallPart& part = parts_[w];
  const double c = part.axis == 0 ? p.x[i] : part.axis == 1 ? p.y[i] : p.z[i];
  const double overlap = p.radius[i] - part.sign * (c - part.position);
  if (overlap <= 0) return;
  double nrm[3] = {0, 0, 0};
  nrm[part.axis] = part.sign;
  out.push_back({std::uint32_t(i), std::uint32_t(w), 0, nrm[0], nrm[1], nrm[2], overlap, 0, 0, 0, 0, 0, 0, nullptr});
}

void Walls::contacts(const Particles& p, std::size_t lo, std::size_t hi, int thread, std::vector<WallContact>& out) {
  out.clear();
  auto near = std::lower_bound(near_.begin(), near_.end(), lo,
                               [](const NearWall& n, std::size_t i) { return n.particle < i; });
  for (; near != near_.end() && near->particle < hi; ++near) {
    if (parts_[near->wall].is_plane()) plane_contact(p, near->particle, near->wall, out);
    else mesh_contacts(near->wall, p, near->particle, out, per_thread_[thread]);
  }
  for (WallContact& c : out) {
    // keyed by wall and feature (the triangle of a mesh)
    c.history = slot_for(c.particle, c.wall << kFeatureBits | c.feature);
    if (!c.history) {  // more simultaneous wall contacts than slots: this one keeps no history
      auto& scratch = per_thread_[thread].scratch;
      std::fill(scratch.begin(), scratch.end(), 0.0);
      c.history = scratch.data();
      ++per_thread_[thread].unslotted;
    }
  }
}

void Walls::mesh_contacts(std::size_t w, const Particles& p, std::size_t i, std::vector<WallContact>& out,
                          PerThread& scratch) {
  WallPart& part = parts_[w];
  const Vec3 world(p.x[i], p.y[i], p.z[i]);
  const Vec3 body = part.motion.to_body(world);
  const double r = p.radius[i];
  if (part.exact && part.exact->covers(body, r)) {
    auto& found = scratch.found;
    found.clear();
    if (part.exact->contacts(body, r, found)) add_found(w, i, found, out);
    return;
  }
  const auto& box = part.mesh->bounds();
  const double reach = r + skin_;
  if ((body.array() < box.lo.array() - reach).any() || (body.array() > box.hi.array() + reach).any()) return;
  const std::size_t slot = slot_[w][i];  // listed near: it has one
  double* check = &check_[w][slot * kCheck];
  double moved2 = (body - Vec3(check[0], check[1], check[2])).squaredNorm();
  if (check[4] < 0 || moved2 > check[4] * check[4]) {
    // The grid's candidates (boxes within r + skin: all others are farther), then only those nearer
    // than r + kKeep * skin (with a relative 1e-6 spare for round-off). The dropped ones cannot
    // touch before the particle has moved their distance less r (the nearest sets the refresh
    // distance), the others not before it has moved skin.
    auto& query = scratch.query;
    query.clear();
    part.mesh->candidates(body, reach, query);
    double dropped = 0;
    check[0] = body.x(), check[1] = body.y(), check[2] = body.z();
    check[3] = part.mesh->keep_within(body, (r + kKeep * skin_) * (1 + 1e-6), query, &scratch.distance, &dropped);
    const double left_out = keep(&candidates_[w][slot * kWords], query, scratch.distance, scratch.order);
    const double reach_out = std::min(dropped, left_out) - r * (1 + 1e-6);
    check[4] = reach_out > 0 ? std::min(skin_, reach_out) : kEveryStep;
    moved2 = 0;
  }
  // Every candidate is at least clearance - |body - at| away (a relative 1e-6 spare for round-off);
  // none at all: clearance infinite.
  const double gap = check[3] - r * (1 + 1e-6);
  if (gap > 0 && gap * gap > moved2) return;
  // The same bound per triangle: only those within r + moved of where they were found may touch,
  // often a third of the candidates. The narrow phase only ever uses the touching ones, so the
  // contacts are the same (in the same order).
  const double within = r * (1 + 1e-6) + std::sqrt(moved2);
  auto& near = scratch.near;
  near.clear();
  if (check[4] == kEveryStep) {  // more than kCandidates may touch: all those just found, in triangle order
    for (std::size_t k = 0; k < scratch.query.size(); ++k)
      if (scratch.distance[k] < within) near.push_back(scratch.query[k]);
    std::sort(near.begin(), near.end());
  } else {
    const std::uint32_t* slots = &candidates_[w][slot * kWords];
    for (std::uint32_t k = 0; k < slots[0]; ++k)
      if (std::bit_cast<float>(slots[2 + 2 * k]) < within) near.push_back(slots[1 + 2 * k]);
  }
  if (near.empty()) return;
  auto& found = scratch.found;
  found.clear();
  part.mesh->contacts(body, r, near, found);
  add_found(w, i, found, out);
}

void Walls::add_found(std::size_t w, std::size_t i, const std::vector<MeshContact>& found,
                      std::vector<WallContact>& out) const {
  const WallPart& part = parts_[w];
  const Vec3 spin = moving_ ? part.motion.angular_velocity() : Vec3::Zero();
  for (const auto& m : found) {
    const Vec3 n = part.motion.to_world_direction(m.normal);
    const Vec3 point = part.motion.to_world(m.point);
    const Vec3 v = moving_ ? part.motion.velocity_at(point) : Vec3::Zero();
    out.push_back({std::uint32_t(i), std::uint32_t(w), m.triangle, n.x(), n.y(), n.z(), m.overlap, v.x(), v.y(),
                     v.z(), spin.x(), spin.y(), spin.z(), nullptr});
  }
}

}  // namespace meltsim::solver::dem
