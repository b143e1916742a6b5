#pragma once
// The measured front of a speed/accuracy table: the points no other point beats on both axes (at
// least as fast and at most as wrong, better on one). Plain functions; any thread.

#include <cstddef>
#include <vector>

namespace slabcast::bench {

struct TradePoint {
    double pairsPerS = 0;  // more is better
    double error = 0;      // less is better
};

// front[i] is true when point i is on the front. Ties (the same speed and error) are all on it.
std::vector<bool> paretoFront(const std::vector<TradePoint>& points);

}  // namespace slabcast::bench
