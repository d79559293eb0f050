#include "binpick/perception/occupancy_map.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"
#include "binpick/perception/internal/octree.h"

namespace binpick::perception {

void OccupancyMapOptions::Validate() const {
  if (!(std::isfinite(resolution_m) && resolution_m >= 1e-4 && resolution_m <= 1.0)) {
    throw spec::SpecError("resolution_m", "must be in [0.0001, 1] m, got " + std::to_string(resolution_m));
  }
  if (std::isnan(max_range_m)) throw spec::SpecError("max_range_m", "is NaN");
  if (!(prob_hit > 0.5 && prob_hit < 1)) throw spec::SpecError("prob_hit", "must be in (0.5, 1)");
  if (!(prob_miss > 0 && prob_miss < 0.5)) throw spec::SpecError("prob_miss", "must be in (0, 0.5)");
  if (!(clamp_min > 0 && clamp_min < clamp_max && clamp_max < 1)) {
    throw spec::SpecError("clamp_min", "need 0 < clamp_min < clamp_max < 1");
  }
  if (!(occupied_threshold > clamp_min && occupied_threshold < clamp_max)) {
    throw spec::SpecError("occupied_threshold", "must lie between clamp_min and clamp_max");
  }
}

namespace internal {

void Configure(octomap::OcTree& tree, const OccupancyMapOptions& options) {
  tree.setProbHit(options.prob_hit);
  tree.setProbMiss(options.prob_miss);
  tree.setClampingThresMin(options.clamp_min);
  tree.setClampingThresMax(options.clamp_max);
  tree.setOccupancyThres(options.occupied_threshold);
}

TreeAgreement CompareTrees(const octomap::OcTree& a, const octomap::OcTree& b) {
  TreeAgreement g;
  auto visit = [&g](const octomap::OcTree& x, const octomap::OcTree& y) {
    const int depth = static_cast<int>(x.getTreeDepth());
    for (auto it = x.begin_leafs(), end = x.end_leafs(); it != end; ++it) {
      const int n = 1 << (depth - static_cast<int>(it.getDepth()));
      const octomap::OcTreeKey k0 = it.getIndexKey();
      const bool occupied = x.isNodeOccupied(*it);
      for (int dz = 0; dz < n; ++dz) {
        for (int dy = 0; dy < n; ++dy) {
          for (int dx = 0; dx < n; ++dx) {
            const octomap::OcTreeKey k(static_cast<octomap::key_type>(k0[0] + dx),
                                       static_cast<octomap::key_type>(k0[1] + dy),
                                       static_cast<octomap::key_type>(k0[2] + dz));
            const octomap::OcTreeNode* other = y.search(k);
            const bool same = other != nullptr && y.isNodeOccupied(other) == occupied;
            (occupied ? g.occupied : g.free) += 1;
            (occupied ? g.occupied_same : g.free_same) += same;
          }
        }
      }
    }
  };
  visit(a, b);
  visit(b, a);
  return g;
}

}  // namespace internal

OccupancyMap::OccupancyMap(const OccupancyMapOptions& options) {
  options.Validate();
  impl_ = std::make_unique<Impl>(options);
}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(const OccupancyMap& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
OccupancyMap& OccupancyMap::operator=(const OccupancyMap& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

double OccupancyMap::resolution() const { return impl_->tree.getResolution(); }

Occupancy OccupancyMap::At(const Eigen::Vector3d& p_W) const {
  if (!p_W.allFinite()) return Occupancy::kUnknown;
  const octomap::OcTreeNode* node = impl_->tree.search(p_W.x(), p_W.y(), p_W.z());
  if (node == nullptr) return Occupancy::kUnknown;
  return impl_->tree.isNodeOccupied(node) ? Occupancy::kOccupied : Occupancy::kFree;
}

std::vector<OccupiedVoxel> OccupancyMap::OccupiedVoxels() const {
  std::vector<OccupiedVoxel> out;
  const auto& tree = impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    out.push_back({Eigen::Vector3d(it.getX(), it.getY(), it.getZ()), it.getSize()});
  }
  return out;
}

std::vector<OccupiedVoxel> OccupancyMap::OccupiedVoxelsIn(const Eigen::AlignedBox3d& box_W) const {
  std::vector<OccupiedVoxel> out;
  if (box_W.isEmpty()) return out;
  const auto& tree = impl_->tree;
  const octomap::point3d lo(static_cast<float>(box_W.min().x()), static_cast<float>(box_W.min().y()),
                            static_cast<float>(box_W.min().z()));
  const octomap::point3d hi(static_cast<float>(box_W.max().x()), static_cast<float>(box_W.max().y()),
                            static_cast<float>(box_W.max().z()));
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    out.push_back({Eigen::Vector3d(it.getX(), it.getY(), it.getZ()), it.getSize()});
  }
  return out;
}

std::size_t OccupancyMap::size() const { return impl_->tree.size(); }
std::size_t OccupancyMap::memory_bytes() const { return impl_->tree.memoryUsage(); }

std::string OccupancyMap::ToBt() const {
  std::ostringstream s;
  if (!impl_->tree.writeBinaryConst(s)) throw geometry::GeometryError("", "cannot serialise the map");
  return s.str();
}

void OccupancyMap::WriteBt(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw geometry::GeometryError(path, "cannot open for writing");
    if (!impl_->tree.writeBinaryConst(f) || !f.flush()) {
      throw geometry::GeometryError(path, "write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw geometry::GeometryError(path, "cannot rename the written file into place");
  }
}

OccupancyMap OccupancyMap::ReadBt(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw geometry::GeometryError(path, "cannot open");
  std::string line;
  std::getline(f, line);
  if (line.rfind("# Octomap OcTree binary file", 0) != 0) {
    throw geometry::GeometryError(path, "not an OctoMap binary (.bt) file: the first line is not "
                                        "'# Octomap OcTree binary file'");
  }
  f.seekg(0);
  internal::Octree probe(0.1);
  if (!probe.readBinary(f) || probe.getResolution() <= 0) {
    throw geometry::GeometryError(path, "malformed or truncated OctoMap binary data");
  }
  OccupancyMapOptions options;
  options.resolution_m = probe.getResolution();
  OccupancyMap map(options);
  map.impl_->tree.swapContent(probe);
  return map;
}

namespace {

using octomap::OcTreeKey;
using octomap::OcTreeNode;

constexpr std::uint8_t kEndpoint = 1;  // A kept point ends in this voxel.
constexpr std::uint8_t kDropped = 2;   // A filtered point ends here (ray, no hit).
constexpr int kPyramid = 4;            // Uniformity is summarised up to 16-voxel cubes.

enum State : std::uint8_t { kNone = 0, kMiss = 1, kHit = 2, kMixed = 3 };

// Items per worker at least, in the parallel passes over words and levels.
constexpr std::size_t kMinBlock = 512;

// The updates of one frame, voxel by voxel over the frame's extent in key space, with a
// pyramid of 2^l cubes (uniform: every voxel gets the same update, or none).
class UpdateGrid {
 public:
  // Spans keys lo..hi (inclusive); clears the cells, keeping the memory of earlier frames (a
  // sensor loop then touches no fresh pages).
  void Reset(const std::array<int, 3>& lo, const std::array<int, 3>& hi) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = (lo[a] >> kPyramid) << kPyramid;
      n_[a] = (((hi[a] + 1 + (1 << kPyramid) - 1) >> kPyramid) << kPyramid) - lo_[a];
    }
    cells_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], 0);
  }
  // Index of key k, or -1 outside.
  [[nodiscard]] std::int64_t Index(const OcTreeKey& k) const {
    const int x = k[0] - lo_[0], y = k[1] - lo_[1], z = k[2] - lo_[2];
    if (x < 0 || y < 0 || z < 0 || x >= n_[0] || y >= n_[1] || z >= n_[2]) return -1;
    return (static_cast<std::int64_t>(z) * n_[1] + y) * n_[0] + x;
  }
  std::uint8_t& cell(std::int64_t i) { return cells_[static_cast<std::size_t>(i)]; }

  [[nodiscard]] std::size_t cell_count() const { return cells_.size(); }
  [[nodiscard]] const std::array<int, 3>& lo() const { return lo_; }
  [[nodiscard]] const std::array<int, 3>& n() const { return n_; }

  // Builds the pyramid from the cells and the rays' free bits (one bitset per thread, ORed);
  // returns (hit voxels, miss voxels). Level 0 replaces the cells.
  std::pair<std::size_t, std::size_t> Summarise(const std::vector<std::vector<std::uint64_t>>& free_bits) {
    const std::size_t words = (cells_.size() + 63) / 64;
    const int workers = RangeWorkers(words, kMinBlock);
    std::vector<std::size_t> hits(static_cast<std::size_t>(workers), 0), misses(hits.size(), 0);
    ParallelRanges(words, workers, [&](int t, std::size_t w0, std::size_t w1) {
      std::size_t h = 0, m = 0;  // Local: the workers' counters share a cache line.
      for (std::size_t w = w0; w < w1; ++w) {
        std::uint64_t passed = 0;
        for (const auto& bits : free_bits) passed |= bits[w];
        const std::size_t i1 = std::min(cells_.size(), (w + 1) * 64);
        if (passed == 0 && i1 == (w + 1) * 64) {  // Most of the extent lies outside the view.
          std::uint64_t any = 0;
          for (std::size_t k = 0; k < 8; ++k) {
            std::uint64_t eight;
            std::memcpy(&eight, &cells_[w * 64 + 8 * k], 8);
            any |= eight;
          }
          if (any == 0) continue;
        }
        for (std::size_t i = w * 64; i < i1; ++i, passed >>= 1) {
          // kHit (2) where a kept point ends, else kMiss (1) where a ray passed, else kNone.
          const unsigned hit = cells_[i] & kEndpoint;
          const unsigned miss = (1u - hit) & static_cast<unsigned>(passed & 1u);
          h += hit;
          m += miss;
          cells_[i] = static_cast<std::uint8_t>(2u * hit + miss);
        }
      }
      hits[static_cast<std::size_t>(t)] = h;
      misses[static_cast<std::size_t>(t)] = m;
    });
    for (int l = 1; l <= kPyramid; ++l) {
      const int nx = n_[0] >> l, ny = n_[1] >> l, nz = n_[2] >> l;
      const int px = n_[0] >> (l - 1), py = n_[1] >> (l - 1);
      const std::vector<std::uint8_t>& below = l == 1 ? cells_ : levels_[l - 1];
      auto& here = levels_[l];
      here.assign(static_cast<std::size_t>(nx) * ny * nz, kNone);
      ParallelRanges(static_cast<std::size_t>(nz), RangeWorkers(static_cast<std::size_t>(nz), kMinBlock),
                     [&](int, std::size_t z0, std::size_t z1) {
        for (int z = static_cast<int>(z0); z < static_cast<int>(z1); ++z) {
          for (int y = 0; y < ny; ++y) {
            for (int x = 0; x < nx; ++x) {
              std::uint8_t s = 0xff;
              bool mixed = false;
              for (int c = 0; c < 8 && !mixed; ++c) {
                const std::size_t j = (static_cast<std::size_t>(2 * z + (c >> 2)) * py + 2 * y + ((c >> 1) & 1)) * px +
                                      2 * x + (c & 1);
                const std::uint8_t t = below[j];
                if (t == kMixed || (s != 0xff && t != s)) mixed = true;
                s = t;
              }
              here[(static_cast<std::size_t>(z) * ny + y) * nx + x] = mixed ? std::uint8_t{kMixed} : s;
            }
          }
        }
      });
    }
    return {std::accumulate(hits.begin(), hits.end(), std::size_t{0}), std::accumulate(misses.begin(), misses.end(), std::size_t{0})};
  }

  // The update of the cube of 2^level voxels whose lowest key is `base`.
  [[nodiscard]] State At(int level, const OcTreeKey& base) const {
    const int size = 1 << level;
    std::array<int, 3> rel{};
    for (int a = 0; a < 3; ++a) {
      rel[a] = base[a] - lo_[a];
      if (rel[a] + size <= 0 || rel[a] >= n_[a]) return kNone;
    }
    if (level > kPyramid) return Coarse(level, rel);
    const int nx = n_[0] >> level, ny = n_[1] >> level;
    const std::size_t j = (static_cast<std::size_t>(rel[2] >> level) * ny + (rel[1] >> level)) * nx +
                          (rel[0] >> level);
    return static_cast<State>((level == 0 ? cells_ : levels_[static_cast<std::size_t>(level)])[j]);
  }

 private:
  // A cube larger than the pyramid's top, from the top cells it overlaps: none when none of
  // them has an update, uniform when it lies inside the grid and they all agree.
  [[nodiscard]] State Coarse(int level, const std::array<int, 3>& rel) const {
    const int size = 1 << level;
    std::array<int, 3> c0{}, c1{};
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      inside = inside && rel[a] >= 0 && rel[a] + size <= n_[a];
      c0[a] = std::max(0, rel[a]) >> kPyramid;
      c1[a] = std::min(n_[a], rel[a] + size) >> kPyramid;
    }
    const int nx = n_[0] >> kPyramid, ny = n_[1] >> kPyramid;
    const auto& top = levels_[kPyramid];
    std::uint8_t s = 0xff;
    bool mixed = false;
    for (int z = c0[2]; z < c1[2]; ++z) {
      for (int y = c0[1]; y < c1[1]; ++y) {
        for (int x = c0[0]; x < c1[0]; ++x) {
          const std::uint8_t t = top[(static_cast<std::size_t>(z) * ny + y) * nx + x];
          if (s != 0xff && t != s) mixed = true;
          s = t;
        }
      }
    }
    if (s == 0xff || (!mixed && s == kNone)) return kNone;
    return (mixed || !inside) ? kMixed : static_cast<State>(s);
  }

  std::array<int, 3> lo_{}, n_{};
  std::vector<std::uint8_t> cells_;
  std::array<std::vector<std::uint8_t>, kPyramid + 1> levels_;
};

// Applies the grid's updates below `node` (the cube of 2^level voxels at `base`), as
// OccupancyOcTreeBase::updateNodeRecurs would voxel by voxel (non-lazy: prune, else refresh
// the inner occupancy on the way up).
class BulkUpdater {
 public:
  BulkUpdater(internal::Octree& tree, const UpdateGrid& grid)
      : tree_(tree), grid_(grid), hit_(tree.getProbHitLog()), miss_(tree.getProbMissLog()) {}

  void Run() {
    bool created = false;
    OcTreeNode* root = tree_.EnsureRoot(created);
    Descend(root, created, static_cast<int>(tree_.getTreeDepth()), OcTreeKey(0, 0, 0));
  }

 private:
  void Descend(OcTreeNode* node, bool just_created, int level, const OcTreeKey& base) {
    const int child_level = level - 1;
    for (unsigned i = 0; i < 8; ++i) {
      OcTreeKey child_base = base;
      child_base[0] = static_cast<octomap::key_type>(child_base[0] | ((i & 1u) << child_level));
      child_base[1] = static_cast<octomap::key_type>(child_base[1] | (((i >> 1) & 1u) << child_level));
      child_base[2] = static_cast<octomap::key_type>(child_base[2] | (((i >> 2) & 1u) << child_level));
      const State s = grid_.At(child_level, child_base);
      if (s == kNone) continue;
      bool child_created = false;
      if (!tree_.nodeChildExists(node, i)) {
        if (!tree_.nodeHasChildren(node) && !just_created) {
          tree_.expandNode(node);  // A pruned leaf: its children inherit its value.
        } else {
          tree_.createNodeChild(node, i);
          child_created = true;
        }
      }
      OcTreeNode* child = tree_.getNodeChild(node, i);
      if (s != kMixed && !tree_.nodeHasChildren(child)) {
        // Every voxel of this cube gets the same update and the tree holds the cube as one
        // node: updating each voxel and pruning would leave exactly this.
        tree_.updateNodeLogOdds(child, s == kHit ? hit_ : miss_);
      } else {
        Descend(child, child_created, child_level, child_base);
      }
    }
    if (tree_.nodeHasChildren(node) && !tree_.pruneNode(node)) node->updateOccupancyChildren();
  }

  internal::Octree& tree_;
  const UpdateGrid& grid_;
  float hit_, miss_;
};

// The keys OcTreeBaseImpl::computeRayKeys(origin, end) returns (origin's voxel included,
// end's excluded), by its own arithmetic on the same types, set as bits of the grid's voxels
// instead of appended to a KeyRay. Every key it sets lies between the two ends' keys, which
// the grid holds (it spans all ends and the origin), so only the linear index is stepped.
void CastRay(const internal::Octree& tree, const UpdateGrid& grid, const octomap::point3d& origin,
             const octomap::point3d& end, std::vector<std::uint64_t>& bits) {
  OcTreeKey key_origin, key_end;
  if (!tree.coordToKeyChecked(origin, key_origin) || !tree.coordToKeyChecked(end, key_end)) return;
  if (key_origin == key_end) return;
  const std::int64_t stride[3] = {1, grid.n()[0], static_cast<std::int64_t>(grid.n()[0]) * grid.n()[1]};
  std::int64_t index = grid.Index(key_origin);
  const std::int64_t end_index = grid.Index(key_end);
  assert(index >= 0 && end_index >= 0);
  std::uint64_t* const words = bits.data();
  words[index >> 6] |= std::uint64_t{1} << (index & 63);

  octomap::point3d direction = end - origin;
  const float length = static_cast<float>(direction.norm());
  direction /= length;
  const double resolution = tree.getResolution();
  std::int64_t step[3];
  double t_max[3];
  double t_delta[3];
  for (unsigned i = 0; i < 3; ++i) {
    const int s = direction(i) > 0.0 ? 1 : (direction(i) < 0.0 ? -1 : 0);
    step[i] = s * stride[i];
    if (s != 0) {
      double border = tree.keyToCoord(key_origin[i]);
      border += static_cast<float>(s * resolution * 0.5);
      t_max[i] = (border - origin(i)) / direction(i);
      t_delta[i] = resolution / std::fabs(direction(i));
    } else {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  // OctoMap's loop (ties go to the later axis), on scalars the compiler keeps in registers.
  double t0 = t_max[0], t1 = t_max[1], t2 = t_max[2];
  const double d0 = t_delta[0], d1 = t_delta[1], d2 = t_delta[2];
  const std::int64_t s0 = step[0], s1 = step[1], s2 = step[2];
  while (true) {
    if (t0 < t1) {
      if (t0 < t2) {
        index += s0;
        t0 += d0;
      } else {
        index += s2;
        t2 += d2;
      }
    } else if (t1 < t2) {
      index += s1;
      t1 += d1;
    } else {
      index += s2;
      t2 += d2;
    }
    if (index == end_index) return;
    if (std::min(std::min(t0, t1), t2) > length) return;
    words[index >> 6] |= std::uint64_t{1} << (index & 63);
  }
}

}  // namespace

InsertStats InsertPoints(OccupancyMap& map, const std::vector<Eigen::Vector3f>& points_W,
                         const Eigen::Vector3d& origin_W, const std::vector<bool>* drop_hit) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!origin_W.allFinite()) throw spec::SpecError("origin_W", "sensor origin is not finite");
  if (drop_hit != nullptr && drop_hit->size() != points_W.size()) {
    throw spec::SpecError("drop_hit", "has " + std::to_string(drop_hit->size()) + " entries for " +
                                          std::to_string(points_W.size()) + " points");
  }
  internal::Octree& tree = map.impl().tree;
  const double max_range = map.impl().options.max_range_m;
  InsertStats stats;
  const octomap::point3d origin(static_cast<float>(origin_W.x()), static_cast<float>(origin_W.y()),
                                static_cast<float>(origin_W.z()));
  OcTreeKey origin_key;
  if (!tree.coordToKeyChecked(origin, origin_key)) {
    throw spec::SpecError("origin_W", "sensor origin lies outside the map's extent");
  }

  // Keys of the points, and their extent.
  std::vector<OcTreeKey> keys;
  std::vector<std::uint8_t> dropped;
  keys.reserve(points_W.size());
  dropped.reserve(points_W.size());
  std::array<int, 3> lo{origin_key[0], origin_key[1], origin_key[2]}, hi = lo;
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    const Eigen::Vector3f& p = points_W[i];
    if (!p.allFinite()) continue;
    OcTreeKey k;
    if (!tree.coordToKeyChecked(octomap::point3d(p.x(), p.y(), p.z()), k)) continue;
    ++stats.points;
    const bool drop = drop_hit != nullptr && (*drop_hit)[i];
    stats.filtered += drop;
    keys.push_back(k);
    dropped.push_back(drop);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min<int>(lo[a], k[a]);
      hi[a] = std::max<int>(hi[a], k[a]);
    }
  }
  if (keys.empty()) {
    stats.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return stats;
  }
  for (int a = 0; a < 3; ++a) {  // A ray's keys may step one past its ends' extent.
    lo[a] = std::max(0, lo[a] - 1);
    hi[a] = std::min(65535, hi[a] + 1);
  }
  // Buffers reused from frame to frame on this thread.
  // (References: a lambda run on the helper thread must see this thread's instances.)
  thread_local UpdateGrid grid_buffer;
  thread_local std::vector<std::vector<std::uint64_t>> free_bits_buffer;
  UpdateGrid& grid = grid_buffer;
  std::vector<std::vector<std::uint64_t>>& free_bits = free_bits_buffer;
  grid.Reset(lo, hi);

  // Distinct endpoint voxels (a voxel with a kept point is a hit even if filtered points end
  // there too).
  std::vector<OcTreeKey> ends;
  ends.reserve(keys.size() / 4);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    std::uint8_t& c = grid.cell(grid.Index(keys[i]));
    if (!dropped[i]) {
      if (!(c & (kEndpoint | kDropped))) ends.push_back(keys[i]);
      c |= kEndpoint;
    } else {
      if (!(c & (kEndpoint | kDropped))) ends.push_back(keys[i]);
      c |= kDropped;
    }
  }
  stats.endpoints = ends.size();

  // Rays to the endpoint voxels' centres, as computeDiscreteUpdate casts them; out of range: a
  // miss ray of the maximum range and no hit.
  std::vector<octomap::point3d> ray_ends(ends.size());
  for (std::size_t i = 0; i < ends.size(); ++i) {
    const octomap::point3d centre = tree.keyToCoord(ends[i]);
    ray_ends[i] = centre;
    if (max_range >= 0 && (centre - origin).norm() > max_range) {
      ray_ends[i] = origin + (centre - origin).normalized() * static_cast<float>(max_range);
      grid.cell(grid.Index(ends[i])) &= static_cast<std::uint8_t>(~kEndpoint);
    }
  }
  const int threads = WorkersFor(ends.size() / 1000);
  free_bits.resize(static_cast<std::size_t>(threads));
  for (auto& bits : free_bits) bits.assign((grid.cell_count() + 63) / 64, 0);
  auto cast = [&](int t) {
    for (std::size_t i = static_cast<std::size_t>(t); i < ray_ends.size(); i += static_cast<std::size_t>(threads)) {
      CastRay(tree, grid, origin, ray_ends[i], free_bits[static_cast<std::size_t>(t)]);
    }
  };
  RunWorkers(threads, cast);
  const auto [hits, misses] = grid.Summarise(free_bits);
  stats.occupied_updates = hits;
  stats.free_updates = misses;
  BulkUpdater(tree, grid).Run();
  stats.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace binpick::perception
