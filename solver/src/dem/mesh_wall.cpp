#include <meltsim/solver/dem/mesh_wall.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace meltsim::solver::dem {

using geometry::Vec3;

namespace {

enum Region : int { kFace, kEdgeAB, kEdgeBC, kEdgeCA, kVertA, kVertB, kVertC };

struct Closest {
  Vec3 q;
  int region;
};

template <class Tri>
Closest closest(const Tri& t, const Vec3& p) {
  // Ericson, Real-Time Collision Detection 5.1.5, with the edge products precomputed:
  // d3 = ab.bp, d4 = ac.bp, d5 = ab.cp, d6 = ac.cp all follow from d1 = ab.ap and d2 = ac.ap.
  const Vec3 ap = p - t.a;
  const double d1 = t.ab.dot(ap), d2 = t.ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {t.a, kVertA};
  const double d3 = d1 - t.abab, d4 = d2 - t.abac;
  if (d3 >= 0 && d4 <= d3) return {t.a + t.ab, kVertB};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {t.a + t.ab * (d1 / (d1 - d3)), kEdgeAB};
  const double d5 = d1 - t.abac, d6 = d2 - t.acac;
  if (d6 >= 0 && d5 <= d6) return {t.a + t.ac, kVertC};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {t.a + t.ac * (d2 / (d2 - d6)), kEdgeCA};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return {t.a + t.ab + (t.ac - t.ab) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), kEdgeBC};
  return {p - t.n * t.n.dot(ap), kFace};  // projection: exact distance along the normal
}

double angle(const Vec3& u, const Vec3& v) { return std::atan2(u.cross(v).norm(), u.dot(v)); }

// The angles a triangle spans at its corners a, b, c.
template <class Tri>
std::array<double, 3> corner_angles(const Tri& t) {
  return {angle(t.ab, t.ac), angle(-t.ab, t.ac - t.ab), angle(-t.ac, t.ab - t.ac)};
}

// Weight of a triangle in the angle-weighted pseudo-normal at its closest point: the angle it
// spans around that point.
double weight(const std::array<double, 3>& corners, int region) {
  switch (region) {
    case kFace: return 2 * std::numbers::pi;
    case kVertA: return corners[0];
    case kVertB: return corners[1];
    case kVertC: return corners[2];
    default: return std::numbers::pi;
  }
}

}  // namespace

MeshWall::MeshWall(const geometry::TriangleMesh& mesh, double bin_size) {
  if (mesh.triangles.empty()) throw std::invalid_argument("MeshWall: empty mesh");
  if (!(bin_size > 0) || !std::isfinite(bin_size))
    throw std::invalid_argument("MeshWall: bin size must be positive");
  if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("MeshWall: too many triangles");

  const std::size_t n = mesh.triangles.size();
  tri_.resize(n);
  box_.resize(n);
  corners_.resize(n);
  std::vector<bool> degenerate(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& f = mesh.triangles[i];
    for (auto v : f)
      if (v >= mesh.vertices.size()) throw std::invalid_argument("MeshWall: vertex index out of range");
    const Vec3 &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]], &c = mesh.vertices[f[2]];
    Tri& t = tri_[i];
    t.a = a;
    t.ab = b - a;
    t.ac = c - a;
    const Vec3 cr = t.ab.cross(t.ac);
    t.abab = t.ab.squaredNorm();
    t.abac = t.ab.dot(t.ac);
    t.acac = t.ac.squaredNorm();
    // Zero-area slivers have no normal; a closed mesh's neighbours cover their edges anyway. A NaN
    // normal makes every plane test below fail, so they never touch even if passed as candidates.
    degenerate[i] = !(cr.norm() > 1e-14 * (t.abab + t.acac));
    t.n = degenerate[i] ? Vec3::Constant(std::numeric_limits<double>::quiet_NaN()) : Vec3(cr.normalized());
    box_[i] = {a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c)};
    t.d = t.n.dot(a);
    corners_[i] = corner_angles(t);
    bounds_.expand(box_[i].lo);
    bounds_.expand(box_[i].hi);
  }
  // FNV-1a over the triangle count and each triangle's vertices, as stored
  fingerprint_ = 14695981039346656037ull;
  const auto mix = [&](const void* data, std::size_t bytes) {
    for (std::size_t k = 0; k < bytes; ++k)
      fingerprint_ = (fingerprint_ ^ static_cast<const unsigned char*>(data)[k]) * 1099511628211ull;
  };
  mix(&n, sizeof n);
  for (const Tri& t : tri_) mix(t.a.data(), 3 * sizeof(double)), mix(t.ab.data(), 3 * sizeof(double)), mix(t.ac.data(), 3 * sizeof(double));
  const double scale = bounds_.lo.cwiseAbs().cwiseMax(bounds_.hi.cwiseAbs()).maxCoeff();
  eps_ = 1e-12 * std::max(bounds_.size().norm(), scale);
  if (!(eps_ > 0)) eps_ = std::numeric_limits<double>::min();

  // Grid over the bounds; grow the bin when the cell count would blow up memory.
  double bin = bin_size;
  const Vec3 extent = bounds_.size();
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      dims_[k] = static_cast<int>(std::max(1.0, std::min(std::ceil(extent[k] / bin), 1e9)));
      cells *= dims_[k];
    }
    if (cells <= static_cast<double>(kMaxCells)) break;
    bin *= 1.01 * std::cbrt(cells / static_cast<double>(kMaxCells));
  }
  origin_ = bounds_.lo;
  inv_bin_ = 1 / bin;

  // Cells a triangle goes into: those of its box that its plane passes through. Two passes (count,
  // fill) build the CSR arrays; each cell lists its triangles in increasing id.
  const auto cell_of = [&](double x, int k) {
    return std::clamp(static_cast<int>(std::floor((x - origin_[k]) * inv_bin_)), 0, dims_[k] - 1);
  };
  const auto for_cells = [&](std::size_t i, auto&& f) {
    const Tri& t = tri_[i];
    const double slack = 0.5 * bin * t.n.cwiseAbs().sum() + 4 * eps_;
    std::array<int, 3> lo, hi;
    for (int k = 0; k < 3; ++k) lo[k] = cell_of(box_[i].lo[k], k), hi[k] = cell_of(box_[i].hi[k], k);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Vec3 centre = origin_ + bin * Vec3(x + 0.5, y + 0.5, z + 0.5);
          if (std::abs(t.n.dot(centre - t.a)) <= slack)
            f((static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x);
        }
  };
  const std::size_t ncells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  std::vector<std::size_t> count(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (!degenerate[i]) for_cells(i, [&](std::size_t c) { ++count[c + 1]; });
  for (std::size_t c = 0; c < ncells; ++c) count[c + 1] += count[c];
  if (count[ncells] > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("MeshWall: too many bin entries; use a larger bin size");
  cell_start_.assign(count.begin(), count.end());
  cell_item_.resize(count[ncells]);
  for (std::size_t i = 0; i < n; ++i)
    if (!degenerate[i])
      for_cells(i, [&](std::size_t c) { cell_item_[count[c]++] = static_cast<std::uint32_t>(i); });
}

double MeshWall::box_distance2(const Box& b, const Vec3& p) {
  return (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.0).squaredNorm();
}

void MeshWall::candidates(const Vec3& p, double reach, std::vector<std::uint32_t>& out) const {
  std::array<int, 3> lo, hi;
  for (int k = 0; k < 3; ++k) {
    const double a = (p[k] - reach - origin_[k]) * inv_bin_, b = (p[k] + reach - origin_[k]) * inv_bin_;
    if (!(b >= 0 && a < dims_[k])) return;  // outside the grid (or NaN)
    lo[k] = a > 0 ? static_cast<int>(a) : 0;
    hi[k] = b < dims_[k] - 1 ? static_cast<int>(b) : dims_[k] - 1;
  }
  const std::size_t start = out.size();
  const double reach2 = reach * reach;
  // A triangle is listed in every cell it crosses. Skip repeats by scanning the (short) output
  // before touching its box, a likely cache miss; a long output is deduplicated at the end instead.
  constexpr std::size_t kScan = 32;
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const std::size_t row = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0];
      for (std::uint32_t i = cell_start_[row + lo[0]], end = cell_start_[row + hi[0] + 1]; i < end; ++i) {
        const std::uint32_t t = cell_item_[i];
        if (out.size() - start <= kScan && std::find(out.begin() + start, out.end(), t) != out.end())
          continue;
        const Box& b = box_[t];
        if (box_distance2(b, p) <= reach2) out.push_back(t);
      }
    }
  if (out.size() - start > kScan) {
    std::sort(out.begin() + start, out.end());
    out.erase(std::unique(out.begin() + start, out.end()), out.end());
  }
}

bool MeshWall::any_within(const Vec3& p, double reach) const {
  std::array<int, 3> lo, hi;
  for (int k = 0; k < 3; ++k) {
    const double a = (p[k] - reach - origin_[k]) * inv_bin_, b = (p[k] + reach - origin_[k]) * inv_bin_;
    if (!(b >= 0 && a < dims_[k])) return false;  // outside the grid (NaN too: such a particle fails elsewhere)
    lo[k] = a > 0 ? static_cast<int>(a) : 0;
    hi[k] = b < dims_[k] - 1 ? static_cast<int>(b) : dims_[k] - 1;
  }
  const double reach2 = reach * reach;
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const std::size_t row = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0];
      for (std::uint32_t i = cell_start_[row + lo[0]], end = cell_start_[row + hi[0] + 1]; i < end; ++i)
        if (box_distance2(box_[cell_item_[i]], p) <= reach2) return true;
    }
  return false;
}

double MeshWall::keep_within(const Vec3& p, double reach, std::vector<std::uint32_t>& triangles,
                             std::vector<double>* distances, double* nearest_dropped) const {
  double d2 = std::numeric_limits<double>::infinity(), dropped2 = d2;
  const double reach2 = reach * reach;
  std::size_t kept = 0;
  if (distances) distances->clear();
  for (const std::uint32_t t : triangles) {
    const double e2 = (closest(tri_[t], p).q - p).squaredNorm();
    if (e2 >= reach2) {
      dropped2 = std::min(dropped2, e2);
      continue;
    }
    triangles[kept++] = t;
    if (distances) distances->push_back(std::sqrt(e2));
    d2 = std::min(d2, e2);
  }
  triangles.resize(kept);
  if (nearest_dropped) *nearest_dropped = std::sqrt(dropped2);
  return std::sqrt(d2);
}

bool MeshWall::covered(std::uint32_t t, const Vec3& q, const Vec3& p, const std::uint32_t* list, const Vec3* at,
                       std::size_t count, std::size_t first, double tol2) const {
  const double tol = std::sqrt(tol2);
  // Whether q lies on list[e] and list[e]'s closest point is elsewhere. The tests are a conjunction
  // (their order changes no answer): first those on what the caller's pass already loaded.
  const auto covers = [&](std::size_t e) {
    const std::uint32_t m = list[e];
    if (m == t) return false;
    if (at && (at[e] - q).squaredNorm() <= tol2) return false;  // shares this contact point
    const Tri& M = tri_[m];
    if (!(std::abs(M.n.dot(q - M.a)) <= tol)) return false;
    const Box& b = box_[m];
    if ((q.array() < b.lo.array() - tol).any() || (q.array() > b.hi.array() + tol).any()) return false;
    if (!at && (closest(M, p).q - q).squaredNorm() <= tol2) return false;
    return (closest(M, q).q - q).squaredNorm() <= tol2;  // q is on M, M is closer
  };
  // The triangle of the nearest point first: on a meshed face its neighbours' edge points lie on it.
  if (first < count && covers(first)) return true;
  for (std::size_t e = 0; e < count; ++e)
    if (e != first && covers(e)) return true;
  return false;
}

std::size_t MeshWall::contacts(const Vec3& p, double r, const std::vector<std::uint32_t>& candidates,
                               std::vector<MeshContact>& out) const {
  const double r2 = r * r, tol = std::max(1e-9 * r, eps_), tol2 = tol * tol;

  // Pass 1: nearest touching point and the angle-weighted pseudo-normal of the triangles meeting
  // there; its sign says whether p is inside the solid (exact for closed meshes, Baerentzen-Aanaes).
  bool found = false;
  Vec3 qn, pn;
  double dn2 = 0;
  std::uint32_t tn = 0;
  // The triangles that touch (few) are kept for pass 2, which then needs no second scan.
  constexpr std::size_t kKeep = 24;
  std::array<std::uint32_t, kKeep> touching;
  std::array<Closest, kKeep> touching_at;
  std::array<Vec3, kKeep> touching_q;
  std::size_t kept = 0, nearest = kKeep;
  bool overflow = false;
  for (const std::uint32_t t : candidates) {
    // cheap plane reject (and degenerate ones: NaN); the callers pass few that do not touch, so
    // no box test: it would read another cache line for nothing
    const Tri& T = tri_[t];
    if (!(std::abs(T.n.x() * p.x() + T.n.y() * p.y() + T.n.z() * p.z() - T.d) < r)) continue;
    const Closest c = closest(T, p);
    const double d2 = (p - c.q).squaredNorm();
    if (d2 >= r2) continue;
    const std::size_t here = kept;  // its index in touching (kKeep: not kept)
    if (kept < kKeep) touching[kept] = t, touching_q[kept] = c.q, touching_at[kept++] = c;
    else overflow = true;
    if (found && (c.q - qn).squaredNorm() <= tol2) {
      pn += weight(corners_[t], c.region) * T.n;
      tn = std::min(tn, t);
    } else if (!found || d2 < dn2) {
      found = true;
      qn = c.q;
      dn2 = d2;
      pn = weight(corners_[t], c.region) * T.n;
      tn = t;
      nearest = here;
    }
  }
  if (!found) return 0;
  if ((p - qn).dot(pn) < 0) {
    const double d = std::sqrt(dn2);
    const Vec3 normal = d > tol ? Vec3((qn - p) / d) : Vec3(pn.normalized());
    out.push_back({tn, qn, normal, r + d});
    return 1;
  }

  // Pass 2 (outside): front-side contacts, edge/corner ones filtered and merged as documented.
  const std::size_t start = out.size();
  const std::size_t scan = overflow ? candidates.size() : kept;
  for (std::size_t e = 0; e < scan; ++e) {
    const std::uint32_t t = overflow ? candidates[e] : touching[e];
    const Tri& T = tri_[t];
    const double s = T.n.dot(p - T.a);
    if (!(s >= 0 && s < r)) continue;
    if (overflow && box_distance2(box_[t], p) >= r2) continue;
    const Closest c = overflow ? closest(T, p) : touching_at[e];
    const Vec3 dp = p - c.q;
    const double d2 = dp.squaredNorm();
    if (d2 >= r2) continue;
    MeshContact k{t, c.q, T.n, r - s};
    if (c.region != kFace) {
      // A triangle that q lies on is within |p - q| < r of p, so it is one of the touching ones.
      const bool on_another = overflow ? covered(t, c.q, p, candidates.data(), nullptr, candidates.size(), 0, tol2)
                                       : covered(t, c.q, p, touching.data(), touching_q.data(), kept, nearest, tol2);
      if (on_another) continue;
      const double d = std::sqrt(d2);
      k.overlap = r - d;
      if (d > tol) k.normal = dp / d;  // else p is on the edge: keep the face normal
    }
    auto same = std::find_if(out.begin() + start, out.end(),
                             [&](const MeshContact& o) { return (o.point - k.point).squaredNorm() <= tol2; });
    if (same == out.end()) {
      out.push_back(k);
    } else {
      // Same point seen from another triangle: one contact, on the lowest id, face data preferred.
      const std::uint32_t id = std::min(same->triangle, t);
      if (c.region == kFace) *same = k;
      same->triangle = id;
    }
  }
  return out.size() - start;
}

}  // namespace meltsim::solver::dem
