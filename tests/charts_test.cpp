// Seams, charts and the atlas (paper §5): analytic fixtures with known answers,
// the filleted box for features, the teapot (when ../shared is present), and the
// properties the issue asks for, checked on the tessellated UVs independently.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <set>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/pattern.h"
#include "polygon.h"

using namespace nurbs_atlas;
using fixtures::sharedModel;

namespace {

Model boxModel() { return filletedBox(2.0, 1.4, 0.8, 0.25, 0.25); }

/// Every patch in exactly one chart, charts listing their patches.
void checkPartition(const AtlasResult& a, int patches) {
    std::vector<int> seen(patches, 0);
    for (std::size_t c = 0; c < a.charts.size(); ++c)
        for (int p : a.charts[c].patches) {
            ++seen[p];
            CHECK(a.patches[p].chart == static_cast<int>(c));
        }
    for (int p = 0; p < patches; ++p) CHECK(seen[p] == 1);
}

double chartDiagonal(const AtlasChart& c) { return (c.hi - c.lo).norm(); }

double smallestSewnChart(const AtlasResult& a) {
    double smallest = 1e300;
    for (std::size_t k = 0; k < a.seams.seams.size(); ++k)
        if (a.seamStates[k] == SeamState::Sewn)
            smallest = std::min(smallest, chartDiagonal(a.charts[a.patches[a.seams.seams[k].a].chart]));
    return smallest;
}

/// The independent check on a tessellation: no overlaps, no flips.
UvCheck checkMesh(const Model& m, const AtlasResult& a, int resolution = 8) {
    const AtlasMesh mesh = atlasMesh(m, a, resolution);
    const UvCheck c = checkAtlasMesh(a, mesh);
    INFO("overlaps within " << c.overlapsWithinCharts << " between " << c.overlapsBetweenCharts << " flipped "
                            << c.flipped << " seam gap " << c.maxSeamGap);
    CHECK(c.overlapsWithinCharts == 0);
    CHECK(c.overlapsBetweenCharts == 0);
    CHECK(c.flipped == 0);
    return c;
}

}  // namespace

TEST_CASE("polygon intersection area is exact and ignores touching boundaries", "[charts][polygon]") {
    using detail::Region2;
    auto square = [](double x, double y, double s) {
        return Region2{{{x, y}, {x + s, y}, {x + s, y + s}, {x, y + s}}};
    };
    CHECK(detail::intersectionArea(square(0, 0, 1), square(0.5, 0, 1), 1e-9) == Approx(0.5));
    CHECK(detail::intersectionArea(square(0, 0, 1), square(0.25, 0.25, 0.5), 1e-9) == Approx(0.25));
    CHECK(detail::intersectionArea(square(0, 0, 1), square(1, 0, 1), 1e-9) == Approx(0.0).margin(1e-12));
    CHECK(detail::intersectionArea(square(0, 0, 1), square(3, 0, 1), 1e-9) == 0.0);
    // The same square counts once; a mirrored copy (clockwise) as well.
    CHECK(detail::intersectionArea(square(0, 0, 1), square(0, 0, 1), 1e-9) == Approx(1.0));
    Region2 cw = square(0.5, 0.5, 1);
    std::reverse(cw[0].begin(), cw[0].end());
    CHECK(detail::intersectionArea(square(0, 0, 1), cw, 1e-9) == Approx(0.25));
    // A hole: the square inside it does not overlap the ring.
    Region2 ring = square(0, 0, 3);
    Region2 hole = square(1, 1, 1);
    std::reverse(hole[0].begin(), hole[0].end());
    ring.push_back(hole[0]);
    CHECK(detail::regionArea(ring) == Approx(8.0));
    CHECK(detail::intersectionArea(ring, square(1, 1, 1), 1e-9) == Approx(0.0).margin(1e-12));
    CHECK(detail::intersectionArea(ring, square(0.5, 0.5, 1), 1e-9) == Approx(0.75));
    // Two neighbours along one curved seam, sampled with different vertices: touching, not overlapping.
    Region2 left{{}}, right{{}};
    const int n = 40;
    for (int k = 0; k <= n; ++k) {  // the shared seam x = 0.05 sin(pi y), y from 0 to 1
        const double y = static_cast<double>(k) / n;
        left[0].push_back({0.05 * std::sin(M_PI * y), y});
    }
    left[0].push_back({-1, 1});
    left[0].push_back({-1, 0});  // counter-clockwise: up the seam, back on the left
    for (int k = 0; k <= n + 3; ++k) {
        const double y = 1.0 - static_cast<double>(k) / (n + 3);
        right[0].push_back({0.05 * std::sin(M_PI * y), y});
    }
    right[0].push_back({1, 0});
    right[0].push_back({1, 1});  // counter-clockwise: down the seam, back on the right
    CHECK(detail::regionArea(left) > 0.0);
    CHECK(detail::regionArea(right) > 0.0);
    CHECK(detail::intersectionArea(left, right, 1e-3) < 1e-6);
}

TEST_CASE("the UV check finds overlaps and flips, and not touching triangles", "[charts][uvcheck]") {
    const std::vector<Eigen::Vector3d> pos = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.2, 0.2, 1}, {1.2, 0.2, 1}, {0.2, 1.2, 1}};
    std::vector<Eigen::Vector2d> uv;
    for (const auto& p : pos) uv.emplace_back(p.x(), p.y());
    // Triangles 0 and 1 touch along an edge; triangle 2 overlaps triangle 0.
    const std::vector<std::array<int, 3>> tris = {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}};
    UvCheck c = checkUvLayout(pos, uv, tris, {0, 0, 1}, {0, 1}, {1, 1});
    CHECK(c.overlapsWithinCharts == 0);
    CHECK(c.overlapsBetweenCharts == 2);  // triangle 2 overlaps both 0 and 1
    CHECK(c.flipped == 0);
    c = checkUvLayout(pos, uv, {{0, 2, 1}}, {0}, {0}, {1});
    CHECK(c.flipped == 1);
    // Regression: a mesher sliver (7e-8 of the mean 3D area on cornetta, UV area -1e-14)
    // has no orientation; a small triangle that is flipped still counts.
    std::vector<Eigen::Vector3d> p2 = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {3, 0, 0}, {2.5, 1e-7, 0},
                                       {5, 0, 0}, {5.01, 0, 0}, {5, 0.01, 0}};
    std::vector<Eigen::Vector2d> uv2;
    for (const auto& q : p2) uv2.emplace_back(q.x(), q.y());
    const std::vector<std::array<int, 3>> t2 = {{0, 1, 2}, {3, 5, 4}, {6, 8, 7}};  // the 2nd and 3rd wound backwards
    c = checkUvLayout(p2, uv2, t2, {0, 1, 2}, {0, 1, 2}, {1, 1, 1});
    CHECK(c.flipped == 1);  // 3e-4 of the mean area: counted; 3e-7 of it: a sliver
}

TEST_CASE("seams: a cylinder of four patches has four smooth seams, a closed patch a self seam", "[charts][seams]") {
    const Model cyl = cylinderPatches(0.5, 1.0, 4);
    const SeamGraph g = buildSeams(cyl);
    REQUIRE(g.seams.size() == 4);
    std::set<std::pair<int, int>> pairs;
    for (const Seam& s : g.seams) {
        CHECK_FALSE(s.self);
        CHECK(s.relativeOrientation == 1);
        CHECK(s.normalDot == Approx(1.0).margin(1e-9));
        CHECK(s.length == Approx(1.0).epsilon(1e-3));
        pairs.insert({s.a, s.b});
        for (int id : s.springs) {  // both ends of every spring are one 3D point
            const Spring& sp = g.springs[id];
            const Eigen::Vector3d pa = cyl.patches[sp.a].surface.evaluatePoint(sp.uvA.x(), sp.uvA.y());
            const Eigen::Vector3d pb = cyl.patches[sp.b].surface.evaluatePoint(sp.uvB.x(), sp.uvB.y());
            CHECK((pa - pb).norm() < 1e-9);
        }
    }
    CHECK(pairs == std::set<std::pair<int, int>>{{0, 1}, {1, 2}, {2, 3}, {0, 3}});

    const Model whole = cylinderPatches(0.5, 1.0, 1);
    const SeamGraph gw = buildSeams(whole);
    REQUIRE(gw.seams.size() == 1);
    CHECK(gw.seams[0].self);
}

TEST_CASE("seams: the filleted box has sharp and smooth seams where they are", "[charts][seams]") {
    const Model box = boxModel();
    const SeamGraph g = buildSeams(box);
    int sharp = 0, smooth = 0;
    for (const Seam& s : g.seams) {
        CHECK_FALSE(s.self);
        if (std::abs(s.normalDot) < 1e-6) ++sharp;
        else if (s.normalDot > 1 - 1e-6) ++smooth;
        // S_u × S_v agree across the seam unless one patch is reversed (bottom, hole wall).
        CHECK(s.relativeOrientation == (box.patches[s.a].reversed == box.patches[s.b].reversed ? 1 : -1));
    }
    CHECK(sharp == 24);   // top and bottom against 4 sides, 4 fillets and 4 hole quarters
    CHECK(smooth == 12);  // sides against fillets, hole quarters against each other
}

TEST_CASE("a cylinder of four patches gives one chart with one cut and seams that meet", "[charts][atlas]") {
    const Model cyl = cylinderPatches(0.5, 1.0, 4);
    const AtlasResult a = buildAtlas(cyl);
    REQUIRE(a.charts.size() == 1);
    int cut = 0;
    for (SeamState s : a.seamStates) cut += s != SeamState::Sewn;
    CHECK(cut == 1);
    CHECK(a.overall.l2Stretch <= 1.001);
    CHECK(a.overall.foldovers == 0);
    CHECK(a.chartStats.maxGapAfter <= 1e-4);
    checkPartition(a, 4);
    const UvCheck c = checkMesh(cyl, a);
    CHECK(c.seamPairs > 0);
    CHECK(c.maxSeamGap <= 1e-4 * chartDiagonal(a.charts[0]));
}

TEST_CASE("a mirrored patch is turned to agree with its neighbours", "[charts][atlas]") {
    Model cyl = cylinderPatches(0.5, 1.0, 4);
    // Reverse patch 1's u direction: same surface, opposite S_u × S_v.
    NurbsSurface& s = cyl.patches[1].surface;
    std::vector<Eigen::Vector3d> pts(s.points.size());
    std::vector<double> w(s.weights.size());
    for (int j = 0; j < s.countV; ++j)
        for (int i = 0; i < s.countU; ++i) {
            pts[j * s.countU + i] = s.point(s.countU - 1 - i, j);
            if (!w.empty()) w[j * s.countU + i] = s.weight(s.countU - 1 - i, j);
        }
    std::vector<double> k(s.knotsU.size());
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = s.knotsU.front() + s.knotsU.back() - s.knotsU[k.size() - 1 - i];
    s.points = pts;
    s.weights = w;
    s.knotsU = k;
    const SeamGraph g = buildSeams(cyl);
    int mirrored = 0;
    for (const Seam& sm : g.seams) mirrored += sm.relativeOrientation < 0;
    CHECK(mirrored == 2);
    const AtlasResult a = buildAtlas(cyl);
    CHECK(a.charts.size() == 1);
    CHECK(a.overall.l2Stretch <= 1.001);
    CHECK(a.overall.foldovers == 0);
    checkMesh(cyl, a);
}

TEST_CASE("the filleted box: charts break at sharp seams before smooth ones, and no chart overlaps itself", "[charts][atlas]") {
    const Model box = boxModel();
    const AtlasResult a = buildAtlas(box);
    const auto& seams = a.seams.seams;
    auto smooth = [&](int k) { return seams[k].normalDot > 1 - 1e-6; };
    auto sharp = [&](int k) { return std::abs(seams[k].normalDot) < 1e-6; };
    // Charts grow along smooth seams first: every smooth seam is tried before every sharp one
    // (the feature term is 10 at a right angle, the box's seams deform alike), and a larger
    // share of the sharp seams than of the smooth ones stays cut.
    int lastSmooth = -1, firstSharp = 1 << 30, sharpSeams = 0, sharpCut = 0, smoothSeams = 0, smoothCut = 0;
    for (std::size_t i = 0; i < seams.size(); ++i) {
        const int k = static_cast<int>(i);
        if (seams[k].self) continue;
        const bool cut = a.seamStates[k] != SeamState::Sewn;
        if (sharp(k)) {
            ++sharpSeams;
            sharpCut += cut;
            firstSharp = std::min(firstSharp, a.sewOrder[k]);
        } else if (smooth(k)) {
            ++smoothSeams;
            smoothCut += cut;
            lastSmooth = std::max(lastSmooth, a.sewOrder[k]);
        }
    }
    INFO("sharp seams " << sharpSeams << " (" << sharpCut << " cut), smooth " << smoothSeams << " (" << smoothCut
                        << " cut); last smooth tried #" << lastSmooth << ", first sharp #" << firstSharp);
    REQUIRE(sharpSeams > 0);
    REQUIRE(smoothSeams > 0);
    CHECK(lastSmooth < firstSharp);
    CHECK(static_cast<double>(sharpCut) / sharpSeams > static_cast<double>(smoothCut) / smoothSeams);
    CHECK(a.chartStats.overlapsWithinCharts == 0);
    CHECK(a.charts.size() < box.patches.size());
    CHECK(a.overall.l2Stretch <= 1.01);
    checkPartition(a, static_cast<int>(box.patches.size()));
    const UvCheck c = checkMesh(box, a);
    CHECK(c.maxSeamGap <= 1e-3 * smallestSewnChart(a));
}

TEST_CASE("the teapot: whole patches, fewer charts, no overlap, seams continuous", "[charts][atlas][shared]") {
    const std::string path = sharedModel("teapot.bpt");
    if (path.empty()) {
        WARN("../shared/data/models/teapot.bpt not found: skipped (the box and cylinder cover the same paths)");
        return;
    }
    const Model teapot = readBpt(path);
    const AtlasResult a = buildAtlas(teapot);
    checkPartition(a, static_cast<int>(teapot.patches.size()));
    CHECK(a.charts.size() < teapot.patches.size());
    CHECK(a.chartStats.overlapsWithinCharts == 0);
    CHECK(a.overall.l2Stretch <= 1.01);
    const UvCheck c = checkMesh(teapot, a);
    CHECK(c.seamPairs > 0);
    CHECK(c.maxSeamGap <= 1e-3 * smallestSewnChart(a));
}

TEST_CASE("strictness strong keeps every patch within its alpha; none ignores the direction", "[charts][atlas]") {
    Model m = demoModel();
    const Eigen::Vector3d up(0, 0, 1);
    AtlasOptions strong;
    strong.charts.strictness = Strictness::Strong;
    strong.charts.direction = up;
    const AtlasResult a = buildAtlas(m, strong);
    int bounded = 0;
    for (std::size_t p = 0; p < m.patches.size(); ++p) {
        double alpha = 0.0, alphaFinal = 0.0;
        // α of the patch as flattened, and the direction its final texture maps `up` to.
        const FlattenResult f = flattenPatch(m.patches[p]);
        const FitResult fit = fitTextureSurface(m.patches[p], f);
        mainTextureDirection(m.patches[p], fit.texture, up, Strictness::Strong, alpha);
        const Eigen::Vector2d d = mainTextureDirection(m.patches[p], a.patches[p].texture, up, Strictness::Strong, alphaFinal);
        if (!(alpha < M_PI) || d.norm() == 0.0) continue;  // no preferred direction on this patch
        ++bounded;
        const double angle = std::abs(std::atan2(d.x(), d.y()));  // from +V
        INFO(m.patches[p].name << ": angle to +V " << angle << ", alpha " << alpha);
        CHECK(angle <= alpha + 1e-3);
    }
    CHECK(bounded >= 4);  // the vase quarters and the plate at least
    checkMesh(m, a);

    AtlasOptions noneUp, noneSide;
    noneUp.charts.direction = up;
    noneSide.charts.direction = Eigen::Vector3d(1, 0, 0);
    const AtlasResult x = buildAtlas(m, noneUp), y = buildAtlas(m, noneSide);
    REQUIRE(x.patches.size() == y.patches.size());
    for (std::size_t p = 0; p < x.patches.size(); ++p) CHECK(x.patches[p].texture.points == y.patches[p].texture.points);
}

// The order in which charts grow does not depend on the threshold; at a larger one every
// merge is judged against a wider tolerance.
TEST_CASE("the growing order does not depend on the threshold", "[charts][atlas]") {
    const Model model = demoModel();
    std::vector<int> order;
    for (double t : {0.05, 0.5}) {
        AtlasOptions o;
        o.charts.threshold = t;
        const AtlasResult a = buildAtlas(model, o);
        if (order.empty()) order = a.sewOrder;
        else CHECK(a.sewOrder == order);
    }
}

TEST_CASE("regression: the atlas's progress ends at exactly 1", "[charts][atlas]") {
    // flattenModel advanced the context per patch and buildAtlas did again: progress ran to 1.5.
    RunContext ctx(1);
    buildAtlas(boxModel(), {}, &ctx);
    CHECK(ctx.progress() == Approx(1.0));
}

TEST_CASE("the atlas is identical with one and with two threads", "[charts][atlas]") {
    for (const Model& m : {boxModel(), demoModel()}) CHECK(fixtures::sameAtlasWithOneAndTwoThreads(m));
}

namespace {

double pointSegment2(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d d = b - a;
    const double t = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return (a + t * d - p).norm();
}

/// Smallest distance between the outlines of two packed charts.
double gapBetween(const ChartOutline& x, const ChartOutline& y, const PackResult& r, int i, int j) {
    double best = 1e300;
    for (const auto& lx : x.loops)
        for (const auto& p : lx) {
            const Eigen::Vector2d q = packedPoint(r, i, p);
            for (const auto& ly : y.loops)
                for (std::size_t k = 0; k < ly.size(); ++k)
                    best = std::min(best, pointSegment2(q, packedPoint(r, j, ly[k]), packedPoint(r, j, ly[(k + 1) % ly.size()])));
        }
    return best;
}

std::vector<ChartOutline> lShapes(int count) {
    std::vector<ChartOutline> out;
    for (int k = 0; k < count; ++k) {
        const double w = 1.0 + 0.37 * (k % 5), h = 0.6 + 0.23 * (k % 3), t = 0.3;
        ChartOutline c;
        c.loops.push_back({{0, 0}, {w, 0}, {w, t}, {t, t}, {t, h}, {0, h}});
        c.area = w * t + (h - t) * t;
        out.push_back(c);
    }
    return out;
}

}  // namespace

TEST_CASE("packing: charts inside the unit square, apart by the margin, tighter on outlines", "[pack]") {
    const auto charts = lShapes(24);
    for (PackMethod method : {PackMethod::Boxes, PackMethod::Horizon})
        for (bool rotate : {false, true}) {
            PackOptions o;
            o.method = method;
            o.allowRotation = rotate;
            o.textureSize = 1024;
            o.marginPixels = 8;
            const PackResult r = packCharts(charts, o);
            const double margin = 8.0 / 1024;
            INFO("method " << static_cast<int>(method) << " rotate " << rotate << " efficiency " << r.efficiency);
            for (std::size_t i = 0; i < charts.size(); ++i) {
                if (!rotate) CHECK(r.charts[i].quarterTurns == 0);
                for (const auto& l : charts[i].loops)
                    for (const auto& p : l) {
                        const Eigen::Vector2d q = packedPoint(r, static_cast<int>(i), p);
                        CHECK(q.minCoeff() >= margin * 0.5 - 1e-9);
                        CHECK(q.maxCoeff() <= 1.0 - margin * 0.5 + 1e-9);
                    }
                for (std::size_t j = i + 1; j < charts.size(); ++j)
                    CHECK(gapBetween(charts[i], charts[j], r, static_cast<int>(i), static_cast<int>(j)) >= 0.999 * margin);
            }
            CHECK(r.efficiency > 0.3);
            CHECK(r.efficiency <= 1.0);
        }
    PackOptions boxes, horizon;
    boxes.method = PackMethod::Boxes;
    CHECK(packCharts(charts, horizon).efficiency > packCharts(charts, boxes).efficiency);
}

TEST_CASE("regression: slivers thinner than a raster cell keep their margin", "[pack]") {
    // The free placement sampled each raster row at three heights: a sliver between two
    // of them was left out of its mask and other charts were packed over it (Ventilator:
    // 29 overlapping triangle pairs between charts).
    std::vector<ChartOutline> charts;
    for (int k = 0; k < 6; ++k) {
        ChartOutline big;
        big.loops.push_back({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
        big.area = 1.0;
        charts.push_back(big);
    }
    for (int k = 0; k < 30; ++k) {
        const double w = 0.5 + 0.05 * k, t = 0.0002;  // below the first scanline of a cell (~0.006)
        ChartOutline sliver;
        sliver.loops.push_back({{0, 0}, {w, 0.3 * t}, {w, t}, {0, 0.7 * t}});
        sliver.area = w * 0.7 * t;
        charts.push_back(sliver);
    }
    PackOptions o;
    o.method = PackMethod::Free;
    o.allowRotation = false;  // lying flat, each sliver sits under the first scanline of its row
    o.textureSize = 2048;
    o.marginPixels = 4;
    const PackResult r = packCharts(charts, o);
    const double margin = 4.0 / 2048;
    double worst = 1e300;
    for (std::size_t i = 0; i < charts.size(); ++i)
        for (std::size_t j = i + 1; j < charts.size(); ++j)
            worst = std::min(worst, gapBetween(charts[i], charts[j], r, static_cast<int>(i), static_cast<int>(j)));
    INFO("smallest gap " << worst << " (margin " << margin << "), efficiency " << r.efficiency);
    CHECK(worst >= 0.999 * margin);
}

TEST_CASE("the atlas fits the unit square with its margin, and its texture is the packed chart", "[charts][atlas]") {
    const Model m = demoModel();
    AtlasOptions o;
    o.textureSize = 1024;
    o.marginPixels = 8;
    const AtlasResult a = buildAtlas(m, o);
    const double margin = 8.0 / 1024;
    for (std::size_t p = 0; p < m.patches.size(); ++p)
        for (const auto& loop : a.seams.boundaries[p].loops)
            for (const auto& v : loop.vertices) {
                const Eigen::Vector2d t = a.patches[p].texture.evaluatePoint(v.uv.x(), v.uv.y());
                CHECK(t.minCoeff() >= margin * 0.5 - 1e-9);
                CHECK(t.maxCoeff() <= 1.0 - margin * 0.5 + 1e-9);
            }
    CHECK(a.packingEfficiency > 0.3);
    CHECK(a.packingEfficiency <= 1.0);
    checkMesh(m, a);
}

TEST_CASE("buildCharts names what is wrong with its input", "[charts]") {
    const Model m = cylinderPatches(0.5, 1.0, 2);
    const SeamGraph g = buildSeams(m);
    try {
        buildCharts(m, {}, {1, 1}, g);
        FAIL("expected InvalidInput");
    } catch (const InvalidInput& e) {
        CHECK(std::string(e.what()).find("one entry per patch (2)") != std::string::npos);
    }
}

TEST_CASE("the sewing pattern: true size, cut seams labelled on both sides, inner borders dashed", "[pattern]") {
    Model cyl = cylinderPatches(0.5, 1.0, 4);
    cyl.metresPerUnit = 0.1;  // 1 unit = 100 mm: circumference 2π·0.5 units = 314 mm
    const AtlasResult a = buildAtlas(cyl);
    const std::string svg = sewingPatternSvg(cyl, a);
    REQUIRE(svg.rfind("<svg", 0) == 0);
    // One cut seam: its label twice (one per side), plus notches.
    std::size_t count = 0;
    for (std::size_t at = svg.find(">A</text>"); at != std::string::npos; at = svg.find(">A</text>", at + 1)) ++count;
    CHECK(count == 2);
    CHECK(svg.find(">B</text>") == std::string::npos);
    CHECK(svg.find("stroke-dasharray") != std::string::npos);  // the three sewn seams inside the piece
    // The drawing spans the atlas: at least the strip's true length of 314 mm.
    const std::size_t w = svg.find("width=\"");
    const double width = std::stod(svg.substr(w + 7));
    CHECK(width >= 314.0);
    CHECK(width <= 1.0 / a.atlasScale * 100.0 + 2 * 10.0 + 1e-2);  // the atlas side in mm plus the margins (3 decimals)
    const std::string png = layoutPng(a, 64);
    REQUIRE(png.size() > 64 * 64 * 3);
    CHECK(png.substr(1, 3) == "PNG");
    CHECK(png.substr(12, 4) == "IHDR");
}

TEST_CASE("packing past the free placement's limit: many charts, each apart by the margin", "[pack]") {
    // 600 charts take the horizon and shelves alone (the free placement is quadratic in
    // the number of charts; 2,600 charts of a 10,000-patch model hung in it).
    const auto charts = lShapes(600);
    PackOptions o;
    o.textureSize = 4096;
    o.marginPixels = 4;
    const PackResult r = packCharts(charts, o);
    const double margin = 4.0 / 4096;
    std::vector<Eigen::Vector2d> lo(charts.size()), hi(charts.size());
    for (std::size_t i = 0; i < charts.size(); ++i) {
        lo[i] = Eigen::Vector2d::Constant(1e300);
        hi[i] = -lo[i];
        for (const auto& l : charts[i].loops)
            for (const auto& p : l) {
                const Eigen::Vector2d q = packedPoint(r, static_cast<int>(i), p);
                lo[i] = lo[i].cwiseMin(q);
                hi[i] = hi[i].cwiseMax(q);
            }
        CHECK(lo[i].minCoeff() >= margin * 0.5 - 1e-9);
        CHECK(hi[i].maxCoeff() <= 1.0 - margin * 0.5 + 1e-9);
    }
    int near = 0;
    for (std::size_t i = 0; i < charts.size(); ++i)
        for (std::size_t j = i + 1; j < charts.size(); ++j)
            if ((lo[i].array() <= hi[j].array() + margin).all() && (lo[j].array() <= hi[i].array() + margin).all()) {
                ++near;
                CHECK(gapBetween(charts[i], charts[j], r, static_cast<int>(i), static_cast<int>(j)) >= 0.999 * margin);
            }
    CHECK(near > 0);
    CHECK(r.efficiency > 0.3);
}

TEST_CASE("packing honours cancellation", "[pack]") {
    RunContext ctx(1);
    ctx.cancel();
    for (PackMethod method : {PackMethod::Boxes, PackMethod::Horizon, PackMethod::Free}) {
        PackOptions o;
        o.method = method;
        CHECK_THROWS_AS(packCharts(lShapes(5), o, &ctx), Cancelled);
    }
}

namespace {

Model revolvedPieces(const Profile& profile, int around, double a0 = 0.0) {
    Model m;
    const double pi = 3.14159265358979323846;
    for (int k = 0; k < around; ++k) {
        Patch p;
        p.surface = revolve(profile, a0 + 2 * pi * k / around, a0 + 2 * pi * (k + 1) / around);
        p.name = "piece " + std::to_string(k);
        m.patches.push_back(std::move(p));
    }
    return m;
}

/// A sphere of radius 1 in 8 octants (quarter turns of two quarter arcs).
Model sphereOctants() {
    const double pi = 3.14159265358979323846;
    Model m = revolvedPieces(arcProfile({0, 0}, 1.0, -pi / 2, 0.0), 4);
    const Model top = revolvedPieces(arcProfile({0, 0}, 1.0, 0.0, pi / 2), 4);
    m.patches.insert(m.patches.end(), top.patches.begin(), top.patches.end());
    return m;
}

}  // namespace

TEST_CASE("the threshold decides the charts: never more as it grows, each within it", "[charts][atlas][tolerance]") {
    std::vector<std::pair<std::string, Model>> models = {{"demo", demoModel()}};
    const std::string teapot = sharedModel("teapot.bpt");
    if (!teapot.empty()) models.emplace_back("teapot", readBpt(teapot));
    else FAIL("../shared/data/models/teapot.bpt not found (CI has ../shared)");
    for (const auto& [name, model] : models) {
        std::vector<int> charts;
        const std::vector<TextureSurface> own = fixtures::ownTextures(model);
        for (double t : {0.02, 0.05, 0.1, 0.2, 0.5}) {
            AtlasOptions o;
            o.charts.threshold = t;
            const AtlasResult a = buildAtlas(model, o);
            charts.push_back(static_cast<int>(a.charts.size()));
            INFO(name << " at t = " << t << ": " << a.charts.size() << " charts");
            CHECK(a.overall.foldovers == 0);
            CHECK(a.chartStats.overlapsWithinCharts == 0);
            fixtures::checkChartsWithinTolerance(model, own, a, t);
        }
        INFO(name << ": charts at t = 0.02, 0.05, 0.1, 0.2, 0.5: " << charts[0] << " " << charts[1] << " " << charts[2]
                  << " " << charts[3] << " " << charts[4]);
        CHECK(std::is_sorted(charts.rbegin(), charts.rend()));
        CHECK(charts[4] <= 0.75 * charts[1]);  // clearly fewer at 0.5 than at 0.05
    }
}

TEST_CASE("developable rings are one chart at any threshold; a sphere's octants merge as it grows", "[charts][atlas][tolerance]") {
    const Model cylinder = cylinderPatches(0.5, 1.0, 4);
    const Model cone = revolvedPieces(lineProfile(0.2, 0.0, 0.8, 1.0), 3);
    const Model sphere = sphereOctants();
    std::vector<int> sphereCharts;
    for (double t : {0.02, 0.05, 0.1, 0.2, 0.5}) {
        AtlasOptions o;
        o.charts.threshold = t;
        for (const auto& [name, model] : {std::pair<std::string, const Model*>{"cylinder", &cylinder}, {"cone", &cone}}) {
            const AtlasResult a = buildAtlas(*model, o);
            INFO(name << " at t = " << t);
            CHECK(a.charts.size() == 1);
            CHECK(a.overall.l2Stretch < 1.001);
        }
        const AtlasResult s = buildAtlas(sphere, o);
        INFO("sphere at t = " << t << ": " << s.charts.size() << " charts");
        CHECK(s.overall.foldovers == 0);
        checkMesh(sphere, s);
        sphereCharts.push_back(static_cast<int>(s.charts.size()));
    }
    INFO("sphere charts at t = 0.02, 0.05, 0.1, 0.2, 0.5: " << sphereCharts[0] << " " << sphereCharts[1] << " " << sphereCharts[2] << " " << sphereCharts[3] << " " << sphereCharts[4]);
    CHECK(std::is_sorted(sphereCharts.rbegin(), sphereCharts.rend()));
    CHECK(sphereCharts.back() < sphereCharts.front());
}
