#include "ParetoFront.hpp"

namespace slabcast::bench {

std::vector<bool> paretoFront(const std::vector<TradePoint>& points) {
    std::vector<bool> front(points.size(), true);
    for (std::size_t i = 0; i < points.size(); ++i) {
        for (std::size_t j = 0; j < points.size() && front[i]; ++j) {
            const TradePoint& a = points[j];
            const TradePoint& b = points[i];
            const bool noWorse = a.pairsPerS >= b.pairsPerS && a.error <= b.error;
            const bool better = a.pairsPerS > b.pairsPerS || a.error < b.error;
            if (j != i && noWorse && better) {
                front[i] = false;
            }
        }
    }
    return front;
}

}  // namespace slabcast::bench
