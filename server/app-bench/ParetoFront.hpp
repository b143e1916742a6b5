#pragma once
// The measured front of a speed/accuracy table: the points no other point beats on every axis (at
// least as good on all, better on one). Two axes (speed, error) or any number of costs. Plain
// functions; any thread.

#include <cstddef>
#include <vector>

namespace slabcast::bench {

struct TradePoint {
    double pairsPerS = 0;  // more is better
    double error = 0;      // less is better
};

// front[i] is true when point i is on the front. Ties (the same speed and error) are all on it.
std::vector<bool> paretoFront(const std::vector<TradePoint>& points);

// The same over N axes: costs[i] is point i's coordinates, less better on each (negate one where
// more is better, as pairs/s); every point has the same number of axes. Ties are all on the front.
std::vector<bool> paretoFrontOfCosts(const std::vector<std::vector<double>>& costs);

}  // namespace slabcast::bench
