#include "ParetoFront.hpp"

namespace slabcast::bench {

namespace {

// a beats b: no worse on every axis, better on one.
bool dominates(const std::vector<double>& a, const std::vector<double>& b) {
    bool better = false;
    for (std::size_t k = 0; k < a.size(); ++k) {
        if (a[k] > b[k]) {
            return false;
        }
        better = better || a[k] < b[k];
    }
    return better;
}

}  // namespace

std::vector<bool> paretoFrontOfCosts(const std::vector<std::vector<double>>& costs) {
    std::vector<bool> front(costs.size(), true);
    for (std::size_t i = 0; i < costs.size(); ++i) {
        for (std::size_t j = 0; j < costs.size() && front[i]; ++j) {
            if (j != i && dominates(costs[j], costs[i])) {
                front[i] = false;
            }
        }
    }
    return front;
}

std::vector<bool> paretoFront(const std::vector<TradePoint>& points) {
    std::vector<std::vector<double>> costs;
    costs.reserve(points.size());
    for (const TradePoint& p : points) {
        costs.push_back({-p.pairsPerS, p.error});
    }
    return paretoFrontOfCosts(costs);
}

}  // namespace slabcast::bench
