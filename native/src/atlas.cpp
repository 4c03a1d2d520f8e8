#include "nurbs_atlas/atlas.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "nurbs_atlas/json.h"
#include "nurbs_atlas/options.h"

namespace nurbs_atlas {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

AtlasResult buildAtlas(const Model& model, const AtlasOptions& options, RunContext* context) {
    const auto start = Clock::now();
    validateOrThrow(model);
    checkOptionsOrThrow(options);
    const int n = static_cast<int>(model.patches.size());
    const int threads = context ? context->threads() : 0;
    AtlasResult out;
    // Progress in units of work: the seams (1), one per patch flattened and one per patch
    // fitted, one per seam for the charts (growing advances one per seam it first tries),
    // then packing and measuring (1 each).
    auto stage = [&](const char* name) {
        if (context) context->setStage(name);
    };
    stage("seams");
    auto t = Clock::now();
    out.seams = buildSeams(model, options.seams, context);
    out.seconds.seams = since(t);
    const long ns = static_cast<long>(out.seams.seams.size());
    if (context) {
        context->setTotal(2L * n + ns + 3);
        context->advance();
    }

    stage("flattening");
    t = Clock::now();
    std::vector<FlattenResult> flats = flattenModel(model, options.flatten, context);  // advances n
    out.seconds.flatten = since(t);

    stage("fitting");
    t = Clock::now();
    const std::vector<FitResult> fits = fitTextures(model, flats, options.flatten, options.fit, context);
    out.seconds.fit = since(t);
    if (context) context->advance(n);

    std::vector<TextureSurface> textures(n);
    std::vector<int> orientation(n);
    for (int p = 0; p < n; ++p) {
        textures[p] = fits[p].texture;
        orientation[p] = flats[p].orientation < 0 ? -1 : 1;
    }
    stage("charts");
    ChartResult charts = buildCharts(model, textures, orientation, out.seams, options.charts, context);  // advances ns
    out.seconds.placement = charts.stats.secondsPlacement;
    out.seconds.segmentation = charts.stats.secondsSegmentation;
    out.seconds.overlap = charts.stats.secondsOverlap;
    out.seconds.adjust = charts.stats.secondsAdjust;

    stage("packing");

    // Pack the charts (chart space is model units) into [0,1]², at square texels.
    t = Clock::now();
    const int nc = static_cast<int>(charts.charts.size());
    std::vector<int> chartOf(n);
    for (int p = 0; p < n; ++p) chartOf[p] = charts.placements[p].chart;
    const std::vector<ChartOutline> outlines = chartOutlines(charts.textures, out.seams.boundaries, chartOf, nc);
    PackOptions po = options.pack;
    po.allowRotation = po.allowRotation && options.charts.strictness == Strictness::None;
    std::vector<double> preTurn(nc, 0.0);
    PackResult packed = packTurned(outlines, po, threads, context, preTurn);
    out.atlasScale = packed.scale;
    out.textureWidth = po.textureWidth;
    out.textureHeight = po.textureHeight;
    out.tiles = po.tiles;
    out.charts.resize(nc);
    for (int k = 0; k < nc; ++k) {
        out.charts[k].patches = charts.charts[k];
        out.charts[k].lo = packed.charts[k].lo;
        out.charts[k].hi = packed.charts[k].hi;
        out.charts[k].quarterTurns = packed.charts[k].quarterTurns;
        out.charts[k].tile = packed.charts[k].tile;
        out.charts[k].area = outlines[k].area * packed.scale * packed.scale / packed.extent.prod();
    }
    out.packingEfficiency = packed.efficiency;
    out.patches.resize(n);
    for (int p = 0; p < n; ++p) {
        AtlasPatch& ap = out.patches[p];
        const int k = charts.placements[p].chart;
        ap.texture = charts.textures[p];
        const double c = std::cos(preTurn[k]), sn = std::sin(preTurn[k]);
        for (auto& x : ap.texture.points)
            x = packedPoint(packed, k, turned(x, c, sn));
        ap.chart = k;
        ap.orientation = charts.placements[p].orientation;
        ap.flattenEnergy = flats[p].energy;
        ap.flattenIterations = flats[p].iterations;
        ap.gridFoldovers = flats[p].foldovers;
        ap.fitMaxError = fits[p].maxError;
        ap.insertedKnots = fits[p].insertedKnotsU + fits[p].insertedKnotsV;
    }
    out.seamStates = std::move(charts.seamStates);
    out.sewOrder = std::move(charts.sewOrder);
    out.chartStats = charts.stats;
    out.seconds.pack = since(t);
    if (context) context->advance();

    stage("measuring");
    t = Clock::now();
    // Each patch's samples live only while it is measured; the model-wide figures come
    // from compact summaries (a 10,000-patch model would otherwise hold ~3 GB of samples).
    // On a non-square image (u,v) stretches the atlas by its aspect: measured in atlas units,
    // where texels are square.
    std::vector<DistortionSummary> summary(n);
    const Eigen::Vector2d extent = packed.extent;
    parallelFor(n, threads, context, [&](int p) {
        DistortionAccumulator acc;
        const TextureSurface& uv = out.patches[p].texture;
        const int orientation = out.patches[p].orientation;
        // Two calls, not a conditional expression: one mixing `uv` with a new texture copies `uv`.
        if (extent == Eigen::Vector2d::Ones()) accumulateContinuous(model.patches[p], uv, acc, 4, orientation);
        else accumulateContinuous(model.patches[p], atlasUnits({uv}, extent)[0], acc, 4, orientation);
        out.patches[p].metrics = acc.finish();
        summary[p] = DistortionSummary(acc);
    });
    if (context) context->throwIfCancelled();
    DistortionSummary all;
    for (const auto& a : summary) all.merge(a);  // in patch order: deterministic
    out.overall = all.finish();
    const double tol = options.charts.threshold;
    out.withinTolerance.threshold = tol;
    const auto within = all.within(1.0 + tol);
    out.withinTolerance.area = within[0];
    out.withinTolerance.angle = within[1];
    for (double k : AtlasResult::kWithinLevels) {
        const auto w = all.within(1.0 + k * tol);
        out.withinTolerance.levels.push_back({k * tol, w[0], w[1]});
    }
    out.seconds.metrics = since(t);
    out.seconds.total = since(start);
    if (context) context->advance();
    return out;
}

AtlasMesh atlasMesh(const Model& model, const AtlasResult& atlas, int samplesPerSpan) {
    return atlasMeshOf(tessellateGrid(model, samplesPerSpan), model, atlas);
}

std::vector<TextureSurface> atlasUnits(std::vector<TextureSurface> textures, const Eigen::Vector2d& extent) {
    if (extent != Eigen::Vector2d::Ones())
        for (auto& t : textures)
            for (auto& x : t.points) x = x.cwiseProduct(extent);
    return textures;
}

std::vector<TextureSurface> textureSurfaces(const AtlasResult& atlas) {
    std::vector<TextureSurface> textures;
    textures.reserve(atlas.patches.size());
    for (const auto& p : atlas.patches) textures.push_back(p.texture);
    return textures;
}

AtlasMesh atlasMeshOf(Tessellation mesh, const Model& model, const AtlasResult& atlas, bool followTexture) {
    AtlasMesh m;
    m.mesh = std::move(mesh);
    if (followTexture) refineForTexture(m.mesh, model, textureSurfaces(atlas));
    m.uvs.resize(m.mesh.positions.size());
    for (std::size_t v = 0; v < m.uvs.size(); ++v)
        m.uvs[v] = atlas.patches[m.mesh.vertexPatch[v]].texture.evaluatePoint(m.mesh.parameters[v].x(),
                                                                                m.mesh.parameters[v].y());
    for (std::size_t t = 0; t < m.mesh.triangles.size(); ++t)
        if (atlas.patches[m.mesh.trianglePatch[t]].orientation < 0) std::swap(m.mesh.triangles[t][1], m.mesh.triangles[t][2]);
    return m;
}

UvCheck checkAtlasMesh(const AtlasResult& atlas, const AtlasMesh& m, const UvCheckOptions& options) {
    const int n = static_cast<int>(atlas.patches.size());
    std::vector<int> chart(n), sign(n, 1);
    for (int p = 0; p < n; ++p) chart[p] = atlas.patches[p].chart;
    std::vector<std::pair<int, int>> cut, sewn;
    for (std::size_t k = 0; k < atlas.seams.seams.size(); ++k) {
        const Seam& s = atlas.seams.seams[k];
        (atlas.seamStates[k] == SeamState::Sewn ? sewn : cut).emplace_back(s.a, s.b);
    }
    std::sort(cut.begin(), cut.end());
    std::sort(sewn.begin(), sewn.end());
    UvCheckOptions o = options;
    o.measurePair = [&](int p, int q) {
        return std::binary_search(sewn.begin(), sewn.end(), std::make_pair(p, q)) &&
               !std::binary_search(cut.begin(), cut.end(), std::make_pair(p, q));
    };
    return checkUvLayout(m.mesh.positions, m.uvs, m.mesh.triangles, m.mesh.trianglePatch, chart, sign, o);
}

std::string atlasJson(const Model& model, const AtlasResult& a) {
    JsonWriter w;
    w.beginObject().field("patches", model.patches.size()).field("charts", a.charts.size())
        .field("seams", a.seams.seams.size()).field("springs", a.seams.springs.size())
        .field("packing_efficiency", a.packingEfficiency).field("atlas_scale", a.atlasScale)
        .field("texture_width", a.textureWidth).field("texture_height", a.textureHeight).field("tiles", a.tiles)
        .field("texels_per_mm", a.texelsPerMm(model));
    const ChartStats& s = a.chartStats;
    w.key("chart_stats").beginObject().field("segmentation_cuts", s.cuts).field("trials", s.trials).field("overlap_cuts", s.overlapCuts)
        .field("orientation_cuts", s.orientationCuts).field("adjustment_cuts", s.adjustmentCuts)
        .field("patches_beyond_tolerance", s.patchesBeyondTolerance).field("relaxations", s.relaxations)
        .field("longest_remaining", s.longestRemaining).field("longest_remaining_ratio", s.longestRemainingRatio)
        .field("adjust_rounds", s.adjustRounds).field("max_gap_before", s.maxGapBefore)
        .field("max_gap_after", s.maxGapAfter).field("overlaps_within_charts", s.overlapsWithinCharts).endObject();
    w.key("seconds").beginObject().field("flatten", a.seconds.flatten).field("fit", a.seconds.fit)
        .field("seams", a.seconds.seams).field("placement", a.seconds.placement)
        .field("segmentation", a.seconds.segmentation).field("overlap", a.seconds.overlap)
        .field("adjust", a.seconds.adjust).field("pack", a.seconds.pack).field("metrics", a.seconds.metrics)
        .field("total", a.seconds.total).endObject();
    w.key("overall");
    writeJson(w, a.overall);
    w.key("within_tolerance").beginObject().field("threshold", a.withinTolerance.threshold)
        .field("area", a.withinTolerance.area).field("angle", a.withinTolerance.angle);
    w.key("levels").beginArray();
    for (const auto& l : a.withinTolerance.levels)
        w.beginObject().field("tolerance", l.tolerance).field("area", l.area).field("angle", l.angle).endObject();
    w.endArray().endObject();
    w.key("charts").beginArray();
    for (const auto& c : a.charts) {
        w.beginObject().key("patches").beginArray();
        for (int p : c.patches) w.value(p);
        w.endArray().key("box").array({c.lo.x(), c.lo.y(), c.hi.x(), c.hi.y()}).field("area", c.area)
            .field("udim", 1001 + c.tile).endObject();
    }
    w.endArray();
    w.key("seam_list").beginArray();
    for (std::size_t k = 0; k < a.seams.seams.size(); ++k) {
        const Seam& sm = a.seams.seams[k];
        w.beginObject().field("a", sm.a).field("b", sm.b).field("state", seamStateName(a.seamStates[k]))
            .field("sew_order", a.sewOrder[k]).field("length", sm.length).field("normal_dot", sm.normalDot)
            .field("springs", sm.springs.size()).endObject();
    }
    w.endArray();
    w.key("per_patch").beginArray();
    for (std::size_t p = 0; p < a.patches.size(); ++p) {
        const AtlasPatch& ap = a.patches[p];
        w.beginObject().field("name", model.patches[p].name).field("chart", ap.chart)
            .field("orientation", ap.orientation).field("flatten_energy", ap.flattenEnergy)
            .field("grid_foldovers", ap.gridFoldovers).field("fit_max_error", ap.fitMaxError)
            .field("inserted_knots", ap.insertedKnots);
        w.key("metrics");
        writeJson(w, ap.metrics);
        w.endObject();
    }
    w.endArray().endObject();
    return w.str();
}

}  // namespace nurbs_atlas
