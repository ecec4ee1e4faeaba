#include "shape/max_flow.h"

#include <algorithm>
#include <deque>
#include <limits>

namespace modeshaper::shape::internal {

int MaxFlow::AddEdge(int from, int to, int capacity) {
  const int id = static_cast<int>(edges_.size());
  edges_.push_back({to, head_[static_cast<std::size_t>(from)], capacity, 0});
  head_[static_cast<std::size_t>(from)] = id;
  edges_.push_back({from, head_[static_cast<std::size_t>(to)], 0, 0});
  head_[static_cast<std::size_t>(to)] = id + 1;
  return id;
}

bool MaxFlow::Levels(int source, int sink) {
  level_.assign(head_.size(), -1);
  std::deque<int> queue{source};
  level_[static_cast<std::size_t>(source)] = 0;
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    for (int e = head_[static_cast<std::size_t>(u)]; e >= 0; e = edges_[static_cast<std::size_t>(e)].next) {
      const Edge& ed = edges_[static_cast<std::size_t>(e)];
      if (ed.capacity > ed.flow && level_[static_cast<std::size_t>(ed.to)] < 0) {
        level_[static_cast<std::size_t>(ed.to)] = level_[static_cast<std::size_t>(u)] + 1;
        queue.push_back(ed.to);
      }
    }
  }
  return level_[static_cast<std::size_t>(sink)] >= 0;
}

int MaxFlow::Push(int u, int sink, int limit) {
  if (u == sink) return limit;
  for (int& e = cursor_[static_cast<std::size_t>(u)]; e >= 0; e = edges_[static_cast<std::size_t>(e)].next) {
    Edge& ed = edges_[static_cast<std::size_t>(e)];
    if (ed.capacity <= ed.flow || level_[static_cast<std::size_t>(ed.to)] != level_[static_cast<std::size_t>(u)] + 1) continue;
    const int pushed = Push(ed.to, sink, std::min(limit, ed.capacity - ed.flow));
    if (pushed > 0) {
      ed.flow += pushed;
      edges_[static_cast<std::size_t>(e ^ 1)].flow -= pushed;
      return pushed;
    }
  }
  return 0;
}

int MaxFlow::Solve(int source, int sink) {
  int total = 0;
  while (Levels(source, sink)) {
    cursor_ = head_;
    while (int f = Push(source, sink, std::numeric_limits<int>::max())) total += f;
  }
  return total;
}

}  // namespace modeshaper::shape::internal
