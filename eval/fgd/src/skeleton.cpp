#include "sh/fgd/skeleton.h"

#include <algorithm>
#include <map>
#include <queue>

#include "sh/motion/skeleton.h"

namespace sh::fgd {

Skeleton smplx_skeleton() {
  Skeleton s;
  constexpr int kAbovePelvis = 55;
  s.edges.emplace_back(kAbovePelvis, 0);
  for (int j = 1; j < motion::kNumJoints; ++j) s.edges.emplace_back(motion::kParents[j], j);
  return s;
}

std::vector<std::vector<int>> edge_neighbours(const Skeleton& s, int radius) {
  const int n = s.num_edges();
  std::vector<std::vector<int>> adjacent(n);
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (a == b) continue;
      const auto [a0, a1] = s.edges[a];
      const auto [b0, b1] = s.edges[b];
      if (a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1) adjacent[a].push_back(b);
    }
  }
  std::vector<std::vector<int>> out(n);
  for (int e = 0; e < n; ++e) {
    std::vector<int> dist(n, -1);
    std::queue<int> q;
    dist[e] = 0;
    q.push(e);
    while (!q.empty()) {
      const int u = q.front();
      q.pop();
      if (dist[u] == radius) continue;
      for (int v : adjacent[u]) {
        if (dist[v] < 0) {
          dist[v] = dist[u] + 1;
          q.push(v);
        }
      }
    }
    for (int v = 0; v < n; ++v)
      if (dist[v] >= 0) out[e].push_back(v);
  }
  return out;
}

Pooling pool_skeleton(const Skeleton& s) {
  // Children of each node (edges leaving it), in edge order.
  std::map<int, std::vector<int>> leaving;
  for (int e = 0; e < s.num_edges(); ++e) leaving[s.edges[e].first].push_back(e);
  Pooling p;
  // Walk from the virtual edge: chains start at the children of a branch node (or of the
  // virtual edge's end) and run while their end node has exactly one child.
  std::vector<int> starts;
  auto children = [&](int node) {
    const auto it = leaving.find(node);
    return it == leaving.end() ? std::vector<int>{} : it->second;
  };
  p.groups.push_back({0});
  for (int e : children(s.edges[0].second)) starts.push_back(e);
  for (size_t i = 0; i < starts.size(); ++i) {
    std::vector<int> chain{starts[i]};
    while (true) {
      const std::vector<int> next = children(s.edges[chain.back()].second);
      if (next.size() != 1) {
        for (int e : next) starts.push_back(e);
        break;
      }
      chain.push_back(next[0]);
    }
    size_t k = 0;
    if (chain.size() % 2 == 1) p.groups.push_back({chain[k++]});
    for (; k < chain.size(); k += 2) p.groups.push_back({chain[k], chain[k + 1]});
  }
  // The pooled graph: a group spans from its first edge's start to its last edge's end.
  std::sort(p.groups.begin() + 1, p.groups.end());
  for (const auto& g : p.groups) p.pooled.edges.emplace_back(s.edges[g.front()].first, s.edges[g.back()].second);
  return p;
}

}  // namespace sh::fgd
