// The skeleton graph of the FGD motion autoencoder (BEAT2's "VAESKConv" LocalEncoder, after
// deep-motion-editing's skeleton convolutions; generator-and-benchmark.md 3.1), torch-free.
//
// Edges: one per SMPL-X joint. Edge j > 0 is the bone (parent(j), j); edge 0 is the virtual root
// edge (a node above the pelvis to the pelvis) that carries the global orientation. A skeleton
// convolution lets each output edge see the input edges within `radius` edge steps (edges are
// neighbours when they share a node). Pooling merges consecutive edges of each chain (a path
// between branch nodes or leaves) in pairs; an odd chain keeps its first edge alone, and the
// virtual edge stays alone. On SMPL-X's 55 edges this gives 35, then 20, then 20 again, as the
// reference's LocalEncoder has it.
#pragma once

#include <utility>
#include <vector>

namespace sh::fgd {

struct Skeleton {
  std::vector<std::pair<int, int>> edges;  // (from node, to node); node 55 is above the pelvis
  int num_edges() const { return static_cast<int>(edges.size()); }
};

Skeleton smplx_skeleton();

// neighbours[e] = the edges within `radius` steps of edge e (e included), increasing.
std::vector<std::vector<int>> edge_neighbours(const Skeleton& s, int radius);

struct Pooling {
  std::vector<std::vector<int>> groups;  // input edges of each output edge
  Skeleton pooled;
};
Pooling pool_skeleton(const Skeleton& s);

}  // namespace sh::fgd
