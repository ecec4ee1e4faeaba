#pragma once
// Dinic's maximum flow on a small integer network: the bottleneck assignment of eq. 113 applied
// to constraints as they are written (constraint -> one of its rows, row capacities).
#include <vector>

namespace modeshaper::shape::internal {

class MaxFlow {
 public:
  explicit MaxFlow(int nodes) : head_(static_cast<std::size_t>(nodes), -1) {}
  int AddEdge(int from, int to, int capacity);  // returns the edge id
  int Solve(int source, int sink);
  int Flow(int edge) const { return edges_[static_cast<std::size_t>(edge)].flow; }

 private:
  struct Edge {
    int to, next, capacity, flow;
  };
  bool Levels(int source, int sink);
  int Push(int u, int sink, int limit);
  std::vector<int> head_, level_, cursor_;
  std::vector<Edge> edges_;
};

}  // namespace modeshaper::shape::internal
