#include "confmap/esdf/esdf_integrator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <unordered_map>

#include "confmap/core/error.h"
#include "confmap/core/parallel.h"

namespace confmap {

const std::vector<std::pair<EsdfVariant, std::string>>& EnumNames<EsdfVariant>::Get() {
  static const std::vector<std::pair<EsdfVariant, std::string>> names{{EsdfVariant::kQuasiEuclidean, "quasi_euclidean"},
                                                                      {EsdfVariant::kSite, "site"}};
  return names;
}

void EsdfOptions::Validate(const std::string& context) const {
  if (!(std::isfinite(max_distance) && max_distance > 0))
    Fail("{}.max_distance: must be a positive number of metres, got {}", context, max_distance);
  if (!(std::isfinite(min_weight) && min_weight >= 0)) Fail("{}.min_weight: must be ≥ 0, got {}", context, min_weight);
  if (!(std::isfinite(fixed_band) && fixed_band > 0 && fixed_band <= 4))
    Fail("{}.fixed_band: must be in (0, 4] voxels, got {}", context, fixed_band);
  if (!(std::isfinite(min_change) && min_change >= 0)) Fail("{}.min_change: must be ≥ 0 metres, got {}", context, min_change);
  if (threads < 0) Fail("{}.threads: must be 0 (all cores) or positive, got {}", context, threads);
  if (!std::isfinite(slice_height)) Fail("{}.slice_height: must be a height in metres, got {}", context, slice_height);
}

namespace {
constexpr int kSiteLimit = 127;  // int8 offsets
}  // namespace

void EsdfOptions::Validate(const std::string& context, float voxel_size) const {
  Validate(context);
  if (max_distance > kSiteLimit * voxel_size)
    Fail("{}.max_distance: at most {} voxels ({} m at voxel size {} m), got {}", context, kSiteLimit,
         kSiteLimit * voxel_size, voxel_size, max_distance);
}

namespace {

using EsdfBlock = EsdfLayer::BlockType;

constexpr int kCentre = 13;      // direction index of (0, 0, 0)

int DirectionIndex(int dx, int dy, int dz) { return (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1); }

struct Directions {
  int dx[27], dy[27], dz[27];
  float length[27];
  Directions() {
    for (int k = 0; k < 27; ++k) {
      dx[k] = k % 3 - 1, dy[k] = (k / 3) % 3 - 1, dz[k] = k / 9 - 1;
      length[k] = std::sqrt(static_cast<float>(dx[k] * dx[k] + dy[k] * dy[k] + dz[k] * dz[k]));
    }
  }
};
const Directions kDirections;

// A voxel of the working set: slot id (high bits) and its x, y, z inside the block (8 bits each).
using Address = uint64_t;
inline Address MakeAddress(int slot, int x, int y, int z) {
  return (static_cast<uint64_t>(slot) << 24) | static_cast<uint64_t>(x | (y << 8) | (z << 16));
}

struct Slot {
  EsdfBlock* esdf = nullptr;
  const TsdfBlock* tsdf = nullptr;
  std::array<int32_t, 27> neighbor;  // slot of the adjacent block, -1 none, -2 not looked up yet
  std::vector<uint8_t> dead;         // per voxel: its site was invalidated (empty: none in this block)
};

// Per seeded block: what the sequential part must do afterwards.
struct SeedResult {
  std::vector<Address> lower;           // surface voxels that are new or changed
  std::vector<Address> fill;            // voxels that need their valid neighbours to propagate into them
  std::vector<GlobalVoxelIndex> dead;   // sites whose dependants must be recomputed
};

class Wavefront {
 public:
  Wavefront(const TsdfLayer& tsdf, EsdfLayer& esdf, const EsdfOptions& options, EsdfStats& stats)
      : tsdf_(tsdf),
        esdf_(esdf),
        o_(options),
        stats_(stats),
        g_(esdf.geometry()),
        n_(g_.voxels_per_side()),
        mu_(g_.voxel_size()),
        site_(options.variant == EsdfVariant::kSite) {
    slots_.reserve(esdf.size());
    const int reach = static_cast<int>(std::ceil(o_.max_distance / mu_ - 1e-4f));
    reach_blocks_ = (reach + n_ - 1) / n_;
    bucket_width_ = mu_;
    buckets_.resize(static_cast<std::size_t>(std::ceil(o_.max_distance / bucket_width_)) + 2);
    for (int k = 0; k < 27; ++k)
      linear_offset_[k] = kDirections.dx[k] + n_ * (kDirections.dy[k] + n_ * kDirections.dz[k]);
  }

  // Seeds `blocks` (ESDF blocks exist for all of them) against the TSDF, invalidates what depended
  // on surface voxels that vanished or moved away, and runs the waves.
  // `shell_only[i]`: the block did not change itself, only its outer voxel layer can have gained or
  // lost a zero crossing with a changed neighbour.
  void Run(const std::vector<BlockIndex>& blocks, const std::vector<bool>& shell_only, bool fill) {
    std::vector<int> ids;
    for (const BlockIndex& b : blocks) ids.push_back(SlotOf(b));
    std::vector<SeedResult> results(ids.size());
    ParallelFor(ids.size(), o_.threads, [&](std::size_t i) { Seed(ids[i], shell_only[i], results[i]); });
    stats_.blocks_seeded = ids.size();

    for (const SeedResult& r : results)
      for (Address a : r.lower) PushLower(a);
    std::vector<int> dead_slots;
    for (const SeedResult& r : results)
      for (const GlobalVoxelIndex& site : r.dead) {
        const int id = SlotOf(g_.BlockOf(site));
        if (id < 0) continue;
        Slot& slot = slots_[id];
        if (slot.dead.empty()) {
          slot.dead.assign(g_.voxels_per_block(), 0);
          dead_slots.push_back(id);
        }
        const VoxelIndex local = g_.LocalOf(site);
        const int linear = g_.LinearIndex(local);
        if (!slot.dead[linear]) ++stats_.sites_invalidated;
        slot.dead[linear] = 1;
        // A surface voxel that stays must refill what it loses.
        if (slot.esdf->voxel(linear).surface()) PushLower(MakeAddress(id, local.x, local.y, local.z));
      }

    std::vector<std::vector<Address>> reset;
    if (!dead_slots.empty()) reset = Invalidate(dead_slots);
    if (fill) {
      for (const SeedResult& r : results)
        for (Address a : r.fill) PushNeighbors(a);
      for (const auto& list : reset)
        for (Address a : list) PushNeighbors(a);
    }
    Lower();
    for (int id : dead_slots) slots_[id].dead.clear();
  }

  int SlotOf(const BlockIndex& index) {
    auto it = id_of_.find(index);
    if (it != id_of_.end()) return it->second;
    EsdfBlock* block = esdf_.Find(index);
    if (!block) return -1;
    const int id = static_cast<int>(slots_.size());
    Slot slot;
    slot.esdf = block;
    slot.tsdf = tsdf_.Find(index);
    slot.neighbor.fill(-2);
    slot.neighbor[kCentre] = id;
    slots_.push_back(std::move(slot));
    id_of_.emplace(index, id);
    return id;
  }

 private:
  int Neighbor(int id, int k) {
    int32_t& cached = slots_[id].neighbor[k];
    if (cached == -2) {
      const BlockIndex& b = slots_[id].esdf->index();
      const int found = SlotOf({b.x + kDirections.dx[k], b.y + kDirections.dy[k], b.z + kDirections.dz[k]});
      slots_[id].neighbor[k] = found;  // SlotOf may not reallocate (reserved), but re-index anyway
      return found;
    }
    return cached;
  }

  float FarDistance(bool inside) const { return inside ? -o_.max_distance : o_.max_distance; }

  bool Observed(const TsdfVoxel& t) const { return t.weight > 0.0f && t.weight >= o_.min_weight; }

  // |distance| of a surface voxel, or a negative number if the voxel is none: it needs an observed
  // 26-neighbour of the other sign (a zero crossing), and min(|Φ|, the distance to the crossing
  // interpolated towards each opposite axis neighbour) below the band. The interpolated distance
  // is never below the true one on a plane, and it caps a Φ that grazing views left too large.
  float SurfaceDistance(const BlockIndex& b, const TsdfBlock& block, int x, int y, int z, const TsdfVoxel& t,
                        std::array<const TsdfBlock*, 27>& nbr, std::array<bool, 27>& looked_up) const {
    const bool inside = t.distance < 0.0f;
    const float phi = std::abs(t.distance);
    const bool interior = x > 0 && y > 0 && z > 0 && x < n_ - 1 && y < n_ - 1 && z < n_ - 1;
    const int linear = x + n_ * (y + n_ * z);
    bool crossing = false;
    float distance = phi;
    for (int k = 0; k < 27; ++k) {
      if (k == kCentre) continue;
      const TsdfVoxel* n;
      if (interior) {
        n = &block.voxel(linear + linear_offset_[k]);
      } else {
        int nx = x + kDirections.dx[k], ny = y + kDirections.dy[k], nz = z + kDirections.dz[k];
        const int bx = nx < 0 ? -1 : (nx >= n_ ? 1 : 0), by = ny < 0 ? -1 : (ny >= n_ ? 1 : 0),
                  bz = nz < 0 ? -1 : (nz >= n_ ? 1 : 0);
        const int bk = DirectionIndex(bx, by, bz);
        if (!looked_up[bk]) {
          nbr[bk] = tsdf_.Find({b.x + bx, b.y + by, b.z + bz});
          looked_up[bk] = true;
        }
        if (!nbr[bk]) continue;
        nx -= bx * n_, ny -= by * n_, nz -= bz * n_;
        n = &nbr[bk]->voxel(nx + n_ * (ny + n_ * nz));
      }
      if (!Observed(*n) || (n->distance < 0.0f) == inside) continue;
      crossing = true;
      if (kDirections.length[k] == 1.0f) distance = std::min(distance, mu_ * phi / (phi + std::abs(n->distance)));
    }
    return crossing && distance < o_.fixed_band * mu_ ? distance : -1.0f;
  }

  void Seed(int id, bool shell_only, SeedResult& out) const {
    const Slot& slot = slots_[id];
    const BlockIndex b = slot.esdf->index();
    SeedContext c;
    c.id = id, c.b = b, c.tsdf = slot.tsdf, c.esdf = slot.esdf;
    c.nbr[kCentre] = slot.tsdf;
    c.looked_up[kCentre] = true;
    // Zero crossings need an inside voxel: without one in this block or next to it, skip the search.
    for (int dz = -1; dz <= 1 && !c.near_inside; ++dz)
      for (int dy = -1; dy <= 1 && !c.near_inside; ++dy)
        for (int dx = -1; dx <= 1 && !c.near_inside; ++dx) {
          const TsdfBlock* nb = tsdf_.Find({b.x + dx, b.y + dy, b.z + dz});
          c.near_inside = nb && nb->summary.holds_inside;
        }
    if (c.near_inside && !shell_only) BuildCrossings(c);
    for (int z = 0; z < n_; ++z)
      for (int y = 0; y < n_; ++y) {
        if (shell_only && !(z == 0 || y == 0 || z == n_ - 1 || y == n_ - 1)) {
          SeedVoxel(c, 0, y, z, out);
          SeedVoxel(c, n_ - 1, y, z, out);
          continue;
        }
        for (int x = 0; x < n_; ++x) SeedVoxel(c, x, y, z, out);
      }
  }

  struct SeedContext {
    int id = 0;
    BlockIndex b;
    const TsdfBlock* tsdf = nullptr;
    EsdfBlock* esdf = nullptr;
    std::array<const TsdfBlock*, 27> nbr{};
    std::array<bool, 27> looked_up{};
    bool near_inside = false;
    // For a whole block: the TSDF over the block and a one-voxel border, as sign codes (0 unobserved,
    // 1 outside, 2 inside) and Φ, and per voxel the codes present in its 3×3×3 neighbourhood (OR).
    std::vector<uint8_t> code, around;
    std::vector<float> phi;
  };

  void BuildCrossings(SeedContext& c) const {
    const int p = n_ + 2;
    auto at = [p](int x, int y, int z) { return (x + 1) + p * ((y + 1) + p * (z + 1)); };
    c.code.assign(static_cast<std::size_t>(p) * p * p, 0);
    c.phi.assign(c.code.size(), 0.0f);
    for (int z = -1; z <= n_; ++z)
      for (int y = -1; y <= n_; ++y)
        for (int x = -1; x <= n_; ++x) {
          const int bx = x < 0 ? -1 : (x >= n_ ? 1 : 0), by = y < 0 ? -1 : (y >= n_ ? 1 : 0), bz = z < 0 ? -1 : (z >= n_ ? 1 : 0);
          const int bk = DirectionIndex(bx, by, bz);
          if (!c.looked_up[bk]) {
            c.nbr[bk] = tsdf_.Find({c.b.x + bx, c.b.y + by, c.b.z + bz});
            c.looked_up[bk] = true;
          }
          if (!c.nbr[bk]) continue;
          const TsdfVoxel& t = c.nbr[bk]->voxel((x - bx * n_) + n_ * ((y - by * n_) + n_ * (z - bz * n_)));
          if (!Observed(t)) continue;
          c.code[at(x, y, z)] = t.distance < 0.0f ? 2 : 1;
          c.phi[at(x, y, z)] = t.distance;
        }
    // Separable 3×3×3 OR: along x, then y, then z, each over the range the next pass reads.
    std::vector<uint8_t> a(c.code.size(), 0), b(c.code.size(), 0);
    for (int z = -1; z <= n_; ++z)
      for (int y = -1; y <= n_; ++y)
        for (int x = 0; x < n_; ++x) a[at(x, y, z)] = c.code[at(x - 1, y, z)] | c.code[at(x, y, z)] | c.code[at(x + 1, y, z)];
    for (int z = -1; z <= n_; ++z)
      for (int y = 0; y < n_; ++y)
        for (int x = 0; x < n_; ++x) b[at(x, y, z)] = a[at(x, y - 1, z)] | a[at(x, y, z)] | a[at(x, y + 1, z)];
    c.around.assign(c.code.size(), 0);
    for (int z = 0; z < n_; ++z)
      for (int y = 0; y < n_; ++y)
        for (int x = 0; x < n_; ++x) c.around[at(x, y, z)] = b[at(x, y, z - 1)] | b[at(x, y, z)] | b[at(x, y, z + 1)];
  }

  // SurfaceDistance from the arrays BuildCrossings made.
  float SurfaceDistanceFromCrossings(const SeedContext& c, int x, int y, int z) const {
    const int p = n_ + 2;
    const int i = (x + 1) + p * ((y + 1) + p * (z + 1));
    const uint8_t own = c.code[i], other = own == 1 ? 2 : 1;
    if (!(c.around[i] & other)) return -1.0f;
    const float phi = std::abs(c.phi[i]);
    float distance = phi;
    for (int step : {1, -1, p, -p, p * p, -p * p})
      if (c.code[i + step] == other) distance = std::min(distance, mu_ * phi / (phi + std::abs(c.phi[i + step])));
    return distance < o_.fixed_band * mu_ ? distance : -1.0f;
  }

  // Compares one voxel with its TSDF voxel and records what the change sets off.
  void SeedVoxel(SeedContext& c, int x, int y, int z, SeedResult& out) const {
    static const TsdfVoxel kUnobserved;
    const int linear = x + n_ * (y + n_ * z);
    const TsdfVoxel& t = c.tsdf ? c.tsdf->voxel(linear) : kUnobserved;
    EsdfVoxel& e = c.esdf->voxel(linear);
    const Address addr = MakeAddress(c.id, x, y, z);
    auto site_of = [&] {
      const GlobalVoxelIndex v = g_.GlobalOf(c.b, {x, y, z});
      return GlobalVoxelIndex{v.x + e.site[0], v.y + e.site[1], v.z + e.site[2]};
    };
    if (!Observed(t)) {
      if (e.observed() && e.has_site()) out.dead.push_back(site_of());
      e = EsdfVoxel{};
      return;
    }
    const bool inside = t.distance < 0.0f;
    const float surface_distance = !c.near_inside    ? -1.0f
                                   : !c.code.empty() ? SurfaceDistanceFromCrossings(c, x, y, z)
                                                     : SurfaceDistance(c.b, *c.tsdf, x, y, z, t, c.nbr, c.looked_up);
    if (surface_distance >= 0.0f) {
      const float d = inside ? -surface_distance : surface_distance;
      if (e.surface() && e.inside() == inside) {
        if (std::abs(d - e.distance) <= o_.min_change) return;
        if (std::abs(d) > std::abs(e.distance)) out.dead.push_back(site_of());
        e.distance = d;
        out.lower.push_back(addr);
        return;
      }
      // A path through this voxel (quasi-Euclidean) may have been shorter than its new value.
      if (e.observed() && e.has_site() && (e.inside() != inside || std::abs(d) > std::abs(e.distance)))
        out.dead.push_back(site_of());
      e.distance = d;
      e.site[0] = e.site[1] = e.site[2] = 0;
      e.flags = EsdfVoxel::kObserved | EsdfVoxel::kSurface | EsdfVoxel::kHasSite | (inside ? EsdfVoxel::kInside : 0);
      out.lower.push_back(addr);
      return;
    }
    if (e.observed() && !e.surface() && e.inside() == inside) return;  // unchanged
    if (e.observed() && e.has_site()) out.dead.push_back(site_of());
    e.distance = FarDistance(inside);
    e.site[0] = e.site[1] = e.site[2] = 0;
    e.flags = EsdfVoxel::kObserved | (inside ? EsdfVoxel::kInside : 0);
    out.fill.push_back(addr);
  }

  // Resets every voxel within reach of the dead sites whose distance came from one of them.
  std::vector<std::vector<Address>> Invalidate(const std::vector<int>& dead_slots) {
    const int r = reach_blocks_, side = 2 * r + 1;
    std::vector<char> marked(slots_.capacity(), 0);
    std::vector<int> scan;
    std::unordered_map<BlockIndex, const uint8_t*, BlockIndexHash> dead_of;
    for (int id : dead_slots) {
      dead_of.emplace(slots_[id].esdf->index(), slots_[id].dead.data());
      const BlockIndex c = slots_[id].esdf->index();
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const int s = SlotOf({c.x + dx, c.y + dy, c.z + dz});
            if (s >= 0 && !marked[s]) {
              marked[s] = 1;
              scan.push_back(s);
            }
          }
    }
    std::sort(scan.begin(), scan.end());
    stats_.blocks_scanned = scan.size();
    std::vector<std::vector<Address>> reset(scan.size());
    ParallelFor(scan.size(), o_.threads, [&](std::size_t i) {
      const int id = scan[i];
      EsdfBlock& eb = *slots_[id].esdf;
      const BlockIndex b = eb.index();
      std::vector<const uint8_t*> table(static_cast<std::size_t>(side) * side * side, nullptr);
      bool any = false;
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            auto it = dead_of.find({b.x + dx, b.y + dy, b.z + dz});
            if (it == dead_of.end()) continue;
            table[(dx + r) + side * ((dy + r) + side * (dz + r))] = it->second;
            any = true;
          }
      if (!any) return;
      auto& out = reset[i];
      for (int z = 0; z < n_; ++z)
        for (int y = 0; y < n_; ++y)
          for (int x = 0; x < n_; ++x) {
            EsdfVoxel& e = eb.voxel(x + n_ * (y + n_ * z));
            if ((e.flags & (EsdfVoxel::kObserved | EsdfVoxel::kHasSite | EsdfVoxel::kSurface)) !=
                (EsdfVoxel::kObserved | EsdfVoxel::kHasSite))
              continue;
            const int sx = x + e.site[0], sy = y + e.site[1], sz = z + e.site[2];
            const int bx = static_cast<int>(FloorDiv(sx, n_)), by = static_cast<int>(FloorDiv(sy, n_)),
                      bz = static_cast<int>(FloorDiv(sz, n_));
            const uint8_t* dead = table[(bx + r) + side * ((by + r) + side * (bz + r))];
            if (!dead || !dead[(sx - bx * n_) + n_ * ((sy - by * n_) + n_ * (sz - bz * n_))]) continue;
            e.distance = FarDistance(e.inside());
            e.flags &= ~EsdfVoxel::kHasSite;
            out.push_back(MakeAddress(id, x, y, z));
          }
    });
    for (const auto& list : reset) stats_.voxels_raised += list.size();
    return reset;
  }

  EsdfVoxel& VoxelAt(Address a, int& id, int& x, int& y, int& z) {
    id = static_cast<int>(a >> 24);
    x = static_cast<int>(a & 0xff), y = static_cast<int>((a >> 8) & 0xff), z = static_cast<int>((a >> 16) & 0xff);
    return slots_[id].esdf->voxel(x + n_ * (y + n_ * z));
  }

  int BucketOf(float distance) const {
    return std::min(static_cast<int>(buckets_.size()) - 1, static_cast<int>(std::abs(distance) / bucket_width_));
  }

  void PushLower(Address a) {
    int id, x, y, z;
    EsdfVoxel& v = VoxelAt(a, id, x, y, z);
    if (v.flags & EsdfVoxel::kQueued) return;
    v.flags |= EsdfVoxel::kQueued;
    buckets_[std::max(BucketOf(v.distance), current_)].push_back(a);
  }

  // Queues the valid neighbours of a voxel that lost or never had a distance, so they refill it.
  void PushNeighbors(Address a) {
    int id, x, y, z;
    const EsdfVoxel& v = VoxelAt(a, id, x, y, z);
    if (!v.observed()) return;
    ForEachNeighbor(id, x, y, z, [&](int, EsdfVoxel& w, Address wa) {
      if (w.has_site() && !(w.flags & EsdfVoxel::kQueued) && w.inside() == v.inside()) PushLower(wa);
    });
  }

  template <typename Fn>
  void ForEachNeighbor(int id, int x, int y, int z, Fn&& fn) {
    EsdfBlock& block = *slots_[id].esdf;
    const int linear = x + n_ * (y + n_ * z);
    if (x > 0 && y > 0 && z > 0 && x < n_ - 1 && y < n_ - 1 && z < n_ - 1) {
      const Address base = MakeAddress(id, x, y, z);
      for (int k = 0; k < 27; ++k) {
        if (k == kCentre) continue;
        const int64_t delta = kDirections.dx[k] + 256 * kDirections.dy[k] + 65536 * kDirections.dz[k];
        fn(k, block.voxel(linear + linear_offset_[k]), static_cast<Address>(static_cast<int64_t>(base) + delta));
      }
      return;
    }
    for (int k = 0; k < 27; ++k) {
      if (k == kCentre) continue;
      int nx = x + kDirections.dx[k], ny = y + kDirections.dy[k], nz = z + kDirections.dz[k];
      const int bx = nx < 0 ? -1 : (nx >= n_ ? 1 : 0), by = ny < 0 ? -1 : (ny >= n_ ? 1 : 0),
                bz = nz < 0 ? -1 : (nz >= n_ ? 1 : 0);
      const int nid = (bx | by | bz) ? Neighbor(id, DirectionIndex(bx, by, bz)) : id;
      if (nid < 0) continue;
      nx -= bx * n_, ny -= by * n_, nz -= bz * n_;
      fn(k, slots_[nid].esdf->voxel(nx + n_ * (ny + n_ * nz)), MakeAddress(nid, nx, ny, nz));
    }
  }

  // Dial's algorithm: buckets of one voxel width, each emptied in order; a voxel improved while
  // queued keeps its place, so the result is the label-correcting fixed point either way.
  void Lower() {
    const float max_d = o_.max_distance, mu = mu_;
    for (current_ = 0; current_ < static_cast<int>(buckets_.size()); ++current_) {
      auto& bucket = buckets_[current_];
      for (std::size_t i = 0; i < bucket.size(); ++i) {
        int id, x, y, z;
        EsdfVoxel& u = VoxelAt(bucket[i], id, x, y, z);
        u.flags &= ~EsdfVoxel::kQueued;
        if (!u.has_site()) continue;
        ++stats_.voxels_lowered;
        const float du = std::abs(u.distance);
        const int ux = u.site[0], uy = u.site[1], uz = u.site[2];
        const float base = site_ ? du - mu * std::sqrt(static_cast<float>(ux * ux + uy * uy + uz * uz)) : du;
        const uint8_t sign = u.flags & EsdfVoxel::kInside;
        ForEachNeighbor(id, x, y, z, [&](int k, EsdfVoxel& w, Address wa) {
          const uint8_t f = w.flags;
          if ((f & (EsdfVoxel::kObserved | EsdfVoxel::kSurface)) != EsdfVoxel::kObserved) return;
          if ((f & EsdfVoxel::kInside) != sign) return;
          const int ox = ux - kDirections.dx[k], oy = uy - kDirections.dy[k], oz = uz - kDirections.dz[k];
          if (std::abs(ox) > kSiteLimit || std::abs(oy) > kSiteLimit || std::abs(oz) > kSiteLimit) return;
          const float cand = site_ ? base + mu * std::sqrt(static_cast<float>(ox * ox + oy * oy + oz * oz))
                                    : base + mu * kDirections.length[k];
          if (cand > max_d || cand >= std::abs(w.distance) - 1e-6f) return;
          w.distance = sign ? -cand : cand;
          w.site[0] = static_cast<int8_t>(ox), w.site[1] = static_cast<int8_t>(oy), w.site[2] = static_cast<int8_t>(oz);
          w.flags = f | EsdfVoxel::kHasSite;
          PushLower(wa);
        });
      }
      bucket.clear();
    }
    current_ = 0;
  }

  const TsdfLayer& tsdf_;
  EsdfLayer& esdf_;
  const EsdfOptions& o_;
  EsdfStats& stats_;
  const GridGeometry& g_;
  const int n_;
  const float mu_;
  const bool site_;
  int reach_blocks_ = 1;
  float bucket_width_;
  int current_ = 0;
  int linear_offset_[27];
  std::vector<Slot> slots_;
  std::unordered_map<BlockIndex, int, BlockIndexHash> id_of_;
  std::vector<std::vector<Address>> buckets_;
};

void CheckGeometry(const TsdfLayer& tsdf, const EsdfLayer& esdf, const EsdfOptions& o) {
  const GridGeometry& a = tsdf.geometry();
  const GridGeometry& b = esdf.geometry();
  if (a.voxel_size() != b.voxel_size() || a.voxels_per_side() != b.voxels_per_side())
    Fail("esdf: layer geometry ({} m, {} voxels per side) differs from the TSDF's ({} m, {})", b.voxel_size(),
         b.voxels_per_side(), a.voxel_size(), a.voxels_per_side());
  o.Validate("esdf", a.voxel_size());
}

}  // namespace

EsdfIntegrator::EsdfIntegrator(const EsdfOptions& options) : options_(options) { options_.Validate(); }

EsdfStats EsdfIntegrator::Update(TsdfLayer& tsdf, EsdfLayer& esdf) const {
  CheckGeometry(tsdf, esdf, options_);
  EsdfStats stats;
  const std::vector<BlockIndex> changed = tsdf.TakeChanged(ChangeConsumer::kEsdf);
  stats.tsdf_blocks = changed.size();
  // A changed block can make or unmake surface voxels on the faces of its neighbours.
  std::vector<BlockIndex> seeds;
  for (const BlockIndex& c : changed)
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const BlockIndex b{c.x + dx, c.y + dy, c.z + dz};
          if (tsdf.Find(b)) seeds.push_back(b);
        }
  std::sort(seeds.begin(), seeds.end());
  seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
  std::vector<bool> shell_only;
  for (const BlockIndex& b : seeds) {
    // Blocks new to the ESDF are seeded whole, whatever their TSDF flag said.
    const bool is_new = esdf.Find(b) == nullptr;
    esdf.Allocate(b);
    shell_only.push_back(!is_new && !std::binary_search(changed.begin(), changed.end(), b));
  }
  if (!seeds.empty()) {
    Wavefront wave(tsdf, esdf, options_, stats);
    wave.Run(seeds, shell_only, /*fill=*/true);
  }
  stats.esdf_blocks = esdf.size();
  return stats;
}

EsdfStats EsdfIntegrator::UpdateAll(const TsdfLayer& tsdf, EsdfLayer& esdf) const {
  CheckGeometry(tsdf, esdf, options_);
  EsdfStats stats;
  esdf = EsdfLayer(tsdf.geometry());
  const std::vector<BlockIndex> all = tsdf.SortedIndices();
  for (const BlockIndex& b : all) esdf.Allocate(b);
  stats.tsdf_blocks = all.size();
  Wavefront wave(tsdf, esdf, options_, stats);
  wave.Run(all, std::vector<bool>(all.size(), false), /*fill=*/false);
  stats.esdf_blocks = esdf.size();
  return stats;
}

}  // namespace confmap
