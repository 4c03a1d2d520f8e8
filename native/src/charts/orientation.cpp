// Stage 1 of buildCharts: which patches are mirrored (stages.h).
#include <cmath>
#include <map>
#include <queue>

#include "charts/stages.h"

namespace nurbs_atlas::detail {

std::vector<double> seamWeightKeys(const SeamGraph& g) {
    double heaviest = 0.0;
    for (const Seam& s : g.seams) heaviest = std::max(heaviest, s.weight);
    std::vector<double> key(g.seams.size(), 0.0);
    if (!(heaviest > 0.0)) return key;
    for (std::size_t k = 0; k < g.seams.size(); ++k) key[k] = std::round(g.seams[k].weight / (1e-9 * heaviest));
    return key;
}

Orientation orientPatches(const SeamGraph& g, const std::vector<int>& orientations, ChartResult& out) {
    const int n = static_cast<int>(g.boundaries.size());
    const int ns = static_cast<int>(g.seams.size());
    const std::vector<double> weightKey = seamWeightKeys(g);
    std::vector<int> flip(n, 0);  // 0 unknown, ±1
    std::vector<std::vector<int>> patchSeams(n);
    for (int s = 0; s < ns; ++s)
        if (!g.seams[s].self) {
            patchSeams[g.seams[s].a].push_back(s);
            patchSeams[g.seams[s].b].push_back(s);
        }
    std::vector<int> component(n, -1);
    for (int root = 0; root < n; ++root) {
        if (flip[root]) continue;
        flip[root] = 1;
        component[root] = root;
        std::priority_queue<std::pair<double, int>> frontier;  // (weight, -seam): heaviest, then lowest index
        for (int s : patchSeams[root]) frontier.push({weightKey[s], -s});
        while (!frontier.empty()) {
            const int s = -frontier.top().second;
            frontier.pop();
            const Seam& sm = g.seams[s];
            const int q = flip[sm.a] ? sm.b : sm.a, p = q == sm.a ? sm.b : sm.a;
            if (flip[q]) continue;
            // Consistent when o_p·o_q·relative = +1 with o = orientation × flip.
            flip[q] = orientations[p] * flip[p] * orientations[q] * sm.relativeOrientation;
            component[q] = root;
            for (int s2 : patchSeams[q]) frontier.push({weightKey[s2], -s2});
        }
    }
    // Keep the majority (by area) of each component unflipped: the file's orientation wins.
    {
        std::map<int, double> flipped, all;
        std::vector<double> area(n, 0.0);
        for (int p = 0; p < n; ++p) {
            double A = 0.0;
            for (int L = 0; L < static_cast<int>(g.boundaries[p].loops.size()); ++L) {
                const auto& loop = g.boundaries[p].loops[L];
                // 3D area is not needed exactly: the perimeter² is a fine proxy for the vote.
                for (const auto& v : loop.vertices) A += v.length;
            }
            area[p] = A * A;
            all[component[p]] += area[p];
            if (flip[p] < 0) flipped[component[p]] += area[p];
        }
        for (int p = 0; p < n; ++p)
            if (flipped[component[p]] > 0.5 * all[component[p]]) flip[p] = -flip[p];
    }
    for (int s = 0; s < ns; ++s) {
        const Seam& sm = g.seams[s];
        if (sm.self) continue;
        if (orientations[sm.a] * flip[sm.a] * orientations[sm.b] * flip[sm.b] * sm.relativeOrientation != 1) {
            out.seamStates[s] = SeamState::CutOrientation;
            ++out.stats.orientationCuts;
        }
    }
    return {std::move(flip), std::move(patchSeams)};
}

}  // namespace nurbs_atlas::detail
