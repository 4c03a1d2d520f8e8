// buildCharts: the stages of stages.h in order.
#include "nurbs_atlas/charts.h"

#include <chrono>
#include <map>

#include "charts/stages.h"
#include "union_find.h"

namespace nurbs_atlas {

const char* seamStateName(SeamState s) {
    switch (s) {
        case SeamState::Sewn: return "sewn";
        case SeamState::CutSegmentation: return "cut (deformation)";
        case SeamState::CutOverlap: return "cut (overlap)";
        case SeamState::CutOrientation: return "cut (orientation)";
        case SeamState::CutSelf: return "cut (self)";
        case SeamState::CutAdjustment: return "cut (adjustment)";
    }
    return "?";
}

bool parseSeamState(const std::string& name, SeamState& s) {
    for (SeamState t : {SeamState::Sewn, SeamState::CutSegmentation, SeamState::CutOverlap, SeamState::CutOrientation,
                        SeamState::CutSelf, SeamState::CutAdjustment})
        if (name == seamStateName(t)) {
            s = t;
            return true;
        }
    return false;
}

namespace detail {

std::vector<std::vector<int>> sewnComponents(const SeamGraph& g, const std::vector<SeamState>& states) {
    const int n = static_cast<int>(g.boundaries.size());
    UnionFind comp(n);
    for (std::size_t k = 0; k < g.seams.size(); ++k)
        if (states[k] == SeamState::Sewn) comp.unite(g.seams[k].a, g.seams[k].b);
    std::vector<std::vector<int>> groups;
    std::map<int, int> index;
    for (int p = 0; p < n; ++p) {
        auto it = index.emplace(comp.find(p), static_cast<int>(groups.size())).first;
        if (it->second == static_cast<int>(groups.size())) groups.emplace_back();
        groups[it->second].push_back(p);
    }
    return groups;
}

void assignCharts(const SeamGraph& g, ChartResult& out) {
    out.charts = sewnComponents(g, out.seamStates);
    for (std::size_t k = 0; k < out.charts.size(); ++k)
        for (int p : out.charts[k]) out.placements[p].chart = static_cast<int>(k);
}

}  // namespace detail

ChartResult buildCharts(const Model& model, const std::vector<TextureSurface>& textures,
                        const std::vector<int>& orientations, const SeamGraph& g, const ChartOptions& opt,
                        RunContext* context) {
    using Clock = std::chrono::steady_clock;
    auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
    const int n = static_cast<int>(model.patches.size());
    if (static_cast<int>(textures.size()) != n || static_cast<int>(orientations.size()) != n ||
        static_cast<int>(g.boundaries.size()) != n)
        throw InvalidInput({Problem{-1, "", "textures/orientations/seams",
                                    "one entry per patch (" + std::to_string(n) + ")",
                                    std::to_string(textures.size()) + "/" + std::to_string(orientations.size()) +
                                        "/" + std::to_string(g.boundaries.size())}});
    const detail::ChartInputs in{model, g, opt, context ? context->threads() : 0, context};
    auto t0 = Clock::now();
    ChartResult out;
    out.placements.resize(n);
    const int ns = static_cast<int>(g.seams.size());
    out.seamStates.assign(ns, SeamState::Sewn);
    out.sewOrder.assign(ns, -1);
    for (int s = 0; s < ns; ++s)
        if (g.seams[s].self) out.seamStates[s] = SeamState::CutSelf;

    const detail::Orientation orientation = detail::orientPatches(g, orientations, out);
    detail::RigidPlacement rigid = detail::placePatches(in, textures, orientations, orientation, out);
    out.stats.secondsPlacement = since(t0);
    if (context) context->throwIfCancelled();

    auto t1 = Clock::now();
    detail::ChartChecks checks(in, rigid, out.placements, out.stats);
    // The adjustment's systems per patch, kept across the trials of growing and the final adjustment.
    std::vector<detail::AdjustRows> adjustCache(n);
    std::vector<std::vector<int>> selfSprings(n);
    for (int k = 0; k < static_cast<int>(g.springs.size()); ++k)
        if (g.springs[k].a == g.springs[k].b) selfSprings[g.springs[k].a].push_back(k);
    const detail::AdjustContext actx{in, &adjustCache, &rigid.incident, &selfSprings, &rigid.rows};
    const std::vector<TextureSurface> grown = detail::growCharts(in, actx, rigid, checks, out);
    out.stats.secondsSegmentation = since(t1);

    auto t2 = Clock::now();
    detail::removeOverlaps(in, grown, rigid, checks, out);
    out.stats.secondsOverlap = since(t2);
    if (context) context->throwIfCancelled();

    auto t3 = Clock::now();
    detail::adjustCharts(in, actx, grown, orientation.patchSeams, rigid, checks, out);
    out.stats.secondsAdjust = since(t3);
    return out;
}

}  // namespace nurbs_atlas
