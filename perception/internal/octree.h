#pragma once
/// @file
/// The OctoMap tree behind OccupancyMap, for perception's own .cpp files, tests and benchmarks
/// (never a public header).

#include <octomap/OcTree.h>

#include "binpick/perception/occupancy_map.h"

namespace binpick::perception::internal {

/// octomap::OcTree with access to its root, which the bulk insertion needs to create.
class Octree : public octomap::OcTree {
 public:
  using octomap::OcTree::OcTree;
  octomap::OcTreeNode* EnsureRoot(bool& created) {
    created = false;
    if (root == nullptr) {
      root = new octomap::OcTreeNode();
      ++tree_size;
      created = true;
    }
    return root;
  }
};

/// Applies OccupancyMapOptions' probabilities to a tree.
void Configure(octomap::OcTree& tree, const OccupancyMapOptions& options);

/// How two trees agree, voxel by finest voxel, over every voxel either holds: of the voxels
/// occupied in one of them (counted once per tree that holds them so), how many the other holds
/// occupied too; the same for free.
struct TreeAgreement {
  std::size_t occupied = 0, occupied_same = 0, free = 0, free_same = 0;
  [[nodiscard]] double occupied_share() const { return occupied == 0 ? 1.0 : static_cast<double>(occupied_same) / occupied; }
  [[nodiscard]] double free_share() const { return free == 0 ? 1.0 : static_cast<double>(free_same) / free; }
};
TreeAgreement CompareTrees(const octomap::OcTree& a, const octomap::OcTree& b);

}  // namespace binpick::perception::internal

struct binpick::perception::OccupancyMap::Impl {
  explicit Impl(const OccupancyMapOptions& o) : options(o), tree(o.resolution_m) {
    internal::Configure(tree, o);
  }
  OccupancyMapOptions options;
  internal::Octree tree;
};
