#pragma once
/// @file
/// The OctoMap tree behind OccupancyMap, for perception's own .cpp files, tests and benchmarks
/// (never a public header).

#include <octomap/OcTree.h>

#include "perception/occupancy_map.h"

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

}  // namespace binpick::perception::internal

struct binpick::perception::OccupancyMap::Impl {
  explicit Impl(const OccupancyMapOptions& o) : options(o), tree(o.resolution_m) {
    internal::Configure(tree, o);
  }
  OccupancyMapOptions options;
  internal::Octree tree;
};
