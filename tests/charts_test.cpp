// Seams, charts and the atlas (paper §5): analytic fixtures with known answers,
// the filleted box for features, the teapot (when ../shared is present), and the
// properties the issue asks for, checked on the tessellated UVs independently.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <thread>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/io_bpt.h"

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
    const Model cyl = fixtures::cylinderWithReversedPatch();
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

// Growing tries the seams of a batch side by side on the charts as the batch found them and
// keeps their verdicts in order, a seam whose charts an earlier one joined waiting for the next
// batch; the batch grows with the threads. The teapot's joins fall inside batches of every
// size here: one, three and seven threads give the atlas bit for bit.
TEST_CASE("growing's batches give the atlas of one trial at a time for any thread count", "[charts][atlas][shared]") {
    const Model teapot = readBpt(sharedModel("teapot.bpt"));
    RunContext one(1);
    const AtlasResult a = buildAtlas(teapot, {}, &one);
    REQUIRE(a.charts.size() < teapot.patches.size());
    for (int threads : {3, 7}) {
        INFO(threads << " threads");
        RunContext many(threads);
        const AtlasResult b = buildAtlas(teapot, {}, &many);
        CHECK(b.seamStates == a.seamStates);
        CHECK(b.chartStats.trials == a.chartStats.trials);
        REQUIRE(b.patches.size() == a.patches.size());
        for (std::size_t p = 0; p < a.patches.size(); ++p) CHECK(b.patches[p].texture.points == a.patches[p].texture.points);
    }
}

TEST_CASE("the atlas fits the unit square with its margin, and its texture is the packed chart", "[charts][atlas]") {
    const Model m = demoModel();
    AtlasOptions o;
    o.pack.textureWidth = o.pack.textureHeight = 1024;
    o.pack.marginPixels = 8;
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

TEST_CASE("an atlas on a non-square image keeps square texels on the surface, and its figures", "[charts][atlas]") {
    // The same charts on a 2048 x 512 image and a square one: the UVs take the image's
    // aspect, so that in pixels every edge of the atlas mesh is texels_per_mm times its
    // length on the surface in both directions, and the distortion (measured where texels
    // are square) is the square atlas's.
    const Model m = demoModel();
    AtlasOptions square, wide;
    square.pack.textureWidth = square.pack.textureHeight = 1024;
    wide.pack.textureWidth = 2048;
    wide.pack.textureHeight = 512;
    const AtlasResult a = buildAtlas(m, square), b = buildAtlas(m, wide);
    REQUIRE(b.charts.size() == a.charts.size());
    CHECK(b.overall.l2Stretch == Approx(a.overall.l2Stretch).epsilon(1e-9));
    CHECK(b.overall.lInfStretch == Approx(a.overall.lInfStretch).epsilon(1e-9));
    // (the mean area distortion comes from bins 1/256 of an octave wide on the atlas's own scale)
    CHECK(b.overall.areaMean == Approx(a.overall.areaMean).epsilon(3e-3));
    CHECK(b.overall.angleMean == Approx(a.overall.angleMean).epsilon(1e-9));
    CHECK(b.textureWidth == 2048);
    CHECK(b.textureHeight == 512);
    const AtlasMesh mesh = atlasMesh(m, b, 8);
    const double perUnit = b.texelsPerMm(m) * 1000.0 * m.metresPerUnit;  // pixels per model unit
    // Per direction in the image: edges running mostly across against mostly up.
    double ratio[2] = {0, 0};
    int count[2] = {0, 0};
    for (const auto& t : mesh.mesh.triangles)
        for (int e = 0; e < 3; ++e) {
            const int i = t[e], j = t[(e + 1) % 3];
            const double length = (mesh.mesh.positions[i] - mesh.mesh.positions[j]).norm();
            const Eigen::Vector2d d = (mesh.uvs[i] - mesh.uvs[j]).cwiseProduct(Eigen::Vector2d(2048, 512));
            if (length < 1e-9) continue;
            const int dir = std::abs(d.x()) > std::abs(d.y()) ? 0 : 1;
            ratio[dir] += d.norm() / length;
            ++count[dir];
        }
    REQUIRE(count[0] > 100);
    REQUIRE(count[1] > 100);
    for (int dir : {0, 1}) {
        INFO("direction " << dir << ": " << ratio[dir] / count[dir] << " px per unit, texels_per_mm says " << perUnit);
        CHECK(ratio[dir] / count[dir] == Approx(perUnit).epsilon(0.01));
    }
    // Inside (u,v), half the margin in pixels of each side from the edges.
    for (const Eigen::Vector2d& uv : mesh.uvs) {
        CHECK(uv.x() * 2048 >= 0.5 * wide.pack.marginPixels - 1e-6);
        CHECK(uv.y() * 512 >= 0.5 * wide.pack.marginPixels - 1e-6);
        CHECK(uv.x() * 2048 <= 2048 - 0.5 * wide.pack.marginPixels + 1e-6);
        CHECK(uv.y() * 512 <= 512 - 0.5 * wide.pack.marginPixels + 1e-6);
    }
    checkMesh(m, b);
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
    models.emplace_back("teapot", readBpt(sharedModel("teapot.bpt")));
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
            // Growing and the final check test the same: a chart as grown passes it.
            CHECK(a.chartStats.adjustmentCuts == 0);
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

TEST_CASE("progress only rises, through named stages, to 1", "[charts][atlas]") {
    RunContext ctx(1);
    std::atomic<bool> done{false};
    std::vector<std::pair<std::string, double>> seen;
    std::thread watcher([&] {
        while (!done.load()) {
            seen.emplace_back(ctx.stage(), ctx.progress());
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    buildAtlas(demoModel(), {}, &ctx);
    done = true;
    watcher.join();
    CHECK(ctx.progress() == Approx(1.0));
    CHECK(std::string(ctx.stage()) == "measuring");
    std::set<std::string> stages;
    for (std::size_t k = 0; k < seen.size(); ++k) {
        stages.insert(seen[k].first);
        if (k > 0) CHECK(seen[k].second >= seen[k - 1].second);
    }
    INFO(stages.size() << " stages seen in " << seen.size() << " polls");
    CHECK(stages.count("charts") == 1);  // the longest stage is seen
    for (const auto& s : stages)
        CHECK((s.empty() || s == "seams" || s == "flattening" || s == "fitting" || s == "charts" || s == "packing" ||
               s == "measuring"));
}
