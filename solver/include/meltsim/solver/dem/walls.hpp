#pragma once
// The walls of a scene: plane walls (box scenes) and triangle-mesh parts (ring, stamp, screw, ...),
// each with its rigid motion and temperature. Finds this step's particle-wall contacts and keeps
// their history (tangential spring) per particle, keyed by wall and triangle.
#include <meltsim/geometry/triangle_mesh.hpp>
#include <meltsim/solver/dem/force_kernel.hpp>
#include <meltsim/solver/dem/exact_surface.hpp>
#include <meltsim/solver/dem/mesh_wall.hpp>
#include <meltsim/solver/dem/motion.hpp>
#include <meltsim/solver/dem/particles.hpp>

#include <memory>
#include <string>
#include <vector>

namespace meltsim::solver {
class StateArchive;
}

namespace meltsim::solver::dem {

struct WallPart {
  std::string name;
  double temperature = 293.15;  // K; NaN: adiabatic (no conduction)
  RigidMotion motion;
  // a plane: the half space axis-coordinate >= position (sign +1) or <= position (sign -1) is free
  int axis = -1;
  double position = 0;
  int sign = 1;
  std::unique_ptr<MeshWall> mesh;  // or a triangle mesh in its body frame
  // A mesh part's exact surface, where it answers (ExactSurface::covers); the mesh elsewhere.
  std::unique_ptr<ExactSurface> exact;
  bool is_plane() const { return axis >= 0; }
};

class Walls {
 public:
  // Wall contacts a particle can hold history for: a 4 g apparatus run never held more than 5 at
  // once (contacts_without_history() counts those that find none free).
  static constexpr int kSlots = 6;
  // A contact's key is wall << kFeatureBits | feature, in 32 bits: at most 63 parts, each of fewer
  // than 2^26 triangles (add_mesh refuses more).
  static constexpr int kFeatureBits = 26;
  static constexpr std::size_t kMaxParts = 63;
  // Mesh triangles a particle keeps as candidates per part (those nearest; one with more within
  // reach of touching has its candidates found and tested at every step instead).
  static constexpr int kCandidates = 12;

  std::size_t add_plane(const std::string& name, int axis, double position, int sign, double temperature);
  std::size_t add_mesh(const std::string& name, const geometry::TriangleMesh& body_mesh, RigidMotion motion,
                       double temperature, double bin_size);
  // A mesh part's contacts from its exact surface (body frame) where that covers the particle, from
  // its triangles elsewhere; the surface's feature ids follow the triangles'.
  void set_exact_surface(std::size_t part, std::unique_ptr<ExactSurface> surface);
  std::size_t size() const { return parts_.size(); }
  WallPart& part(std::size_t i) { return parts_[i]; }
  const WallPart& part(std::size_t i) const { return parts_[i]; }

  // Allocates the per-particle history (call once the particles exist, before the run).
  void attach(Particles& p, int history_per_contact, double skin);
  // Advances every moving part by dt; `loads` are last step's forces on the parts (servo input).
  void move(double dt, const std::vector<WallLoad>& loads);
  // Off while a fill settles: the parts stand still, and so do their surfaces at the contacts (a
  // ring that does not turn must not drag the granules either).
  void set_moving(bool moving) { moving_ = moving; }
  // After every neighbour rebuild (particles renumbered, moved up to skin/2 since): lists the
  // particles that can touch each part before the next rebuild, so contacts() skips the others.
  // A particle is listed when it lies within r + skin of a plane, or of a mesh part's triangles
  // (their boxes) plus, for a part that moves, a margin for its motion.
  void refresh(const Particles& p);
  // Whether a moving mesh part has moved farther than its margin since the last refresh: then the
  // lists must be made again before this step's contacts (every caller gets the same answer).
  bool needs_refresh() const;
  // Once per step, before the contacts() calls: a new step for the history slots, `threads` callers.
  void begin_step(const Particles& p, int threads);
  // This step's contacts of particles [lo, hi), in particle order, with pointers into the
  // per-particle history. Called by thread `thread` of a parallel region for its own range.
  void contacts(const Particles& p, std::size_t lo, std::size_t hi, int thread, std::vector<WallContact>& out);
  // Saves or restores the parts' motions and the contact state (history slots, mesh candidates,
  // the particles near planes), so that a restored run finds the same contacts in the same order.
  // A mesh part whose triangles differ from the checkpoint's (another mesher made them, or the
  // checkpoint predates the fingerprint) has its candidates found anew and its contacts' history
  // started afresh: its triangle ids meant other triangles. remeshed() names those parts.
  void checkpoint(StateArchive& ar, const Particles& p);
  const std::vector<std::string>& remeshed() const { return remeshed_; }
  // Contact-steps that found all kSlots history slots of their particle taken: those contacts
  // had no tangential spring in that step (summary.json says how many).
  std::size_t contacts_without_history() const;

 private:
  struct PerThread;
  double* slot_for(std::size_t particle, std::uint32_t key);
  void unfound(std::size_t part, std::uint32_t slot);  // never found: the first test finds them
  // Adds the contact of particle i with plane part w, if they touch.
  void plane_contact(const Particles& p, std::size_t i, std::size_t w, std::vector<WallContact>& out) const;
  void mesh_contacts(std::size_t part, const Particles& p, std::size_t i, std::vector<WallContact>& out,
                     PerThread& scratch);
  // Appends the contacts `found` (body frame) of particle i with part w, in the world frame.
  void add_found(std::size_t w, std::size_t i, const std::vector<MeshContact>& found, std::vector<WallContact>& out) const;

  std::vector<WallPart> parts_;
  std::vector<std::string> remeshed_;  // mesh parts whose checkpointed triangles were not these
  int history_ = 0;
  double skin_ = 0;
  // Per particle, kSlots history slots: the contact's key (kFree: none), the step it was last seen
  // in (the step count's low 32 bits: compared by difference, so the wrap after 2^32 steps is
  // harmless), and its history values. A slot not seen in the previous step has ended: it is reused
  // (and zeroed) lazily, so ending contacts costs nothing. 32 B a slot with 3 history values.
  static constexpr std::uint32_t kFree = 0xffffffffu;
  LineVector<std::uint32_t> keys_, seen_;  // line-aligned: attached to the particles
  LineVector<double> history_values_;
  std::uint64_t step_ = 0;
  void load_slots_of_older_checkpoint(StateArchive& ar, const Particles& p);
  // Mesh candidate triangles per mesh part and particle near it (in a slot of the part's pool, see
  // slot_ below): those within r + skin / 8 of where they were found (body frame), found again once
  // the particle has moved farther than any other triangle could come (at most skin). At most
  // kCandidates, the nearest: the nearest one left out sets the refresh distance as a dropped one
  // does, so the contacts are the same. Per slot kWords words: the count, then
  // each triangle and its distance from there (a float rounded down, so the test keeps every triangle
  // the exact one keeps): a triangle farther than the radius plus the way moved since cannot touch.
  static constexpr std::size_t kWords = 1 + 2 * kCandidates;
  std::vector<std::vector<std::uint32_t>> candidates_;  // [part][slot * kWords]
  // Writes the (at most kCandidates nearest) triangles with their distances into `slots`, in triangle
  // order; returns the distance of the nearest one left out (infinity: none).
  static double keep(std::uint32_t* slots, const std::vector<std::uint32_t>& triangles,
                     const std::vector<double>& distance, std::vector<std::uint32_t>& order);
  // A particle with more than kCandidates triangles within reach of touching has check[4] =
  // kEveryStep: its candidates are found at every step and all of them tested (exact, rare: a sphere
  // on a vertex where many triangles meet).
  static constexpr double kEveryStep = -1;
  // Per mesh part and slot: where the candidates were found (body frame), their clearance, the
  // distance from there to the nearest of them, and how far the particle may move before they
  // must be found again. A particle that moved less than the clearance less its radius touches
  // none of them, so the narrow phase is skipped (exactly: the same contacts, none).
  static constexpr int kCheck = 5;  // at x, y, z, clearance, refresh distance
  // The candidates keep the triangles within r + kKeep * skin: a band so thin that few of them do
  // not touch, refound often (a query on the grid) but far fewer candidates every step.
  static constexpr double kKeep = 0.125;
  std::vector<std::vector<double>> check_;  // [part][slot * kCheck]
  // Per mesh part and particle (attached: it follows the re-sorts), the slot of its candidates and
  // their test, or kNoSlot. Only a particle listed near the part has one (refresh() hands them out
  // and takes back those of particles no longer near, whose candidates are found anew when they
  // come back: the same triangles, so the same contacts). Most granules are near no mesh part or
  // one: 140 B a part and granule became 4 B and 140 B a listed pair.
  static constexpr std::uint32_t kNoSlot = 0xffffffffu;
  std::vector<LineVector<std::uint32_t>> slot_;
  std::vector<std::vector<std::uint32_t>> free_slots_;  // per mesh part
  std::vector<std::uint8_t> slot_held_;                 // refresh()'s scratch
  std::uint32_t take_slot(std::size_t part);            // a free slot, its candidates not found yet
  // The particle-part pairs that can touch until the next refresh, in particle then part order
  // (the order contacts() reports in): only these are tested. A particle moves at most skin from
  // where it was at a refresh (skin / 2 since the last neighbour rebuild, which was at most skin / 2
  // from a refresh made between two); a mesh part at most its margin, or needs_refresh() says so.
  struct NearWall {
    std::uint32_t particle, wall;
  };
  std::vector<NearWall> near_;
  std::size_t refreshed_for_ = 0;  // the particle count of the last refresh
  bool stale_ = true;              // no refresh since attach() or a restore
  // Per part: where it was at the last refresh, and how far it may move from there (0: fixed).
  std::vector<RigidMotion> pose_at_refresh_;
  std::vector<double> margin_;
  double reach_max_ = 0;  // the largest radius at the last refresh
  double motion_since_refresh(std::size_t w) const;
  bool moving_ = true;
  // Per thread, each on cache lines of its own: the vectors' headers are written at every narrow
  // phase, and side by side they made the two threads' caches trade the line (false sharing).
  struct alignas(64) PerThread {
    std::vector<MeshContact> found;
    std::vector<std::uint32_t> near;  // this step's candidates that may touch
    std::vector<std::uint32_t> query;  // a refresh's triangles from the grid, then those kept
    std::vector<double> distance;      // and their distances
    std::vector<std::uint32_t> order;  // keep(): the kept ones, nearest first
    std::vector<double> scratch;  // history of a contact that found no free slot
    std::size_t unslotted = 0;    // how often that happened on this thread
  };
  std::vector<PerThread> per_thread_;
  std::size_t unslotted_before_ = 0;  // of a restored run
};

}  // namespace meltsim::solver::dem
