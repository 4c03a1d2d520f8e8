// Stage 6 of buildCharts: charts whose patches overlap split by clustering (stages.h).
#include <map>
#include <queue>
#include <set>

#include "charts/stages.h"

namespace nurbs_atlas::detail {

void removeOverlaps(const ChartInputs& in, const std::vector<TextureSurface>& grown, RigidPlacement& S,
                    const ChartChecks& checks, ChartResult& out) {
    const SeamGraph& g = in.g;
    const int n = static_cast<int>(in.model.patches.size());
    const int ns = static_cast<int>(g.seams.size());
    auto seamActive = [&](int s) { return out.seamStates[s] == SeamState::Sewn; };
    // 6. Overlap removal (§5.6). The paper tests outlines with the sewn points at their
    // spring centres; we test the outlines as growing left them, which are what the chart
    // looks like, so touching seams do not count as overlaps. Growing checked every join
    // already: this guards its result.
    std::vector<std::vector<int>> overlapsOf(n);
    if (in.opt.removeOverlaps)
        for (const auto& [p, q] : checks.overlapsWithin(grown, sewnComponents(g, out.seamStates))) {
            overlapsOf[p].push_back(q);
            overlapsOf[q].push_back(p);
        }
    // Greedy clustering: heaviest pair of charts first.
    std::vector<int> chartOf(n);
    std::vector<std::vector<int>> members(n);
    std::vector<std::map<int, double>> between(n);  // chart -> neighbour chart -> Σ weight
    for (int p = 0; p < n; ++p) {
        chartOf[p] = p;
        members[p] = {p};
    }
    for (int s = 0; s < ns; ++s)
        if (seamActive(s)) {
            between[g.seams[s].a][g.seams[s].b] += g.seams[s].weight;
            between[g.seams[s].b][g.seams[s].a] += g.seams[s].weight;
        }
    {
        struct Entry {
            double w;
            int x, y;
            bool operator<(const Entry& o) const {
                if (w != o.w) return w < o.w;
                if (x != o.x) return x > o.x;
                return y > o.y;
            }
        };
        std::priority_queue<Entry> pq;
        for (int x = 0; x < n; ++x)
            for (const auto& [y, w] : between[x])
                if (x < y) pq.push({w, x, y});
        std::set<std::pair<int, int>> refused;
        while (!pq.empty()) {
            const Entry e = pq.top();
            pq.pop();
            if (members[e.x].empty() || members[e.y].empty()) continue;  // merged away
            auto it = between[e.x].find(e.y);
            if (it == between[e.x].end() || it->second != e.w) continue;  // stale
            if (refused.count({e.x, e.y})) continue;
            bool clash = false;
            for (int p : members[e.x]) {
                for (int q : overlapsOf[p])
                    if (chartOf[q] == e.y) {
                        clash = true;
                        break;
                    }
                if (clash) break;
            }
            if (clash) {
                refused.insert({e.x, e.y});
                continue;
            }
            // Merge y into x.
            for (int q : members[e.y]) {
                chartOf[q] = e.x;
                members[e.x].push_back(q);
            }
            members[e.y].clear();
            between[e.x].erase(e.y);
            for (const auto& [z, w] : between[e.y]) {
                if (z == e.x) continue;
                between[z].erase(e.y);
                between[e.x][z] += w;
                between[z][e.x] = between[e.x][z];
                const int lo = std::min(e.x, z), hi = std::max(e.x, z);
                // A merged chart is a new pair: an earlier refusal no longer applies to it as a whole,
                // but the clash test above re-checks every patch pair, so re-queue.
                refused.erase({lo, hi});
                pq.push({between[e.x][z], lo, hi});
            }
            between[e.y].clear();
        }
    }
    for (int s = 0; s < ns; ++s)
        if (seamActive(s) && chartOf[g.seams[s].a] != chartOf[g.seams[s].b]) {
            out.seamStates[s] = SeamState::CutOverlap;
            ++out.stats.overlapCuts;
            for (int id : g.seams[s].springs) S.active[id] = 0;
        }
    assignCharts(g, out);
}

}  // namespace nurbs_atlas::detail
