// Packing the charts into the unit square (paper §6).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"

using namespace nurbs_atlas;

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
            o.textureWidth = o.textureHeight = 1024;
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
    o.textureWidth = o.textureHeight = 2048;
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

TEST_CASE("packing past the free placement's limit: many charts, each apart by the margin", "[pack]") {
    // 600 charts take the horizon and shelves alone (the free placement is quadratic in
    // the number of charts; 2,600 charts of a 10,000-patch model hung in it).
    const auto charts = lShapes(600);
    PackOptions o;
    o.textureWidth = o.textureHeight = 4096;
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
ChartOutline rectangle(double w, double h) {
    ChartOutline c;
    c.loops = {{{0, 0}, {w, 0}, {w, h}, {0, h}}};
    c.area = w * h;
    return c;
}
}  // namespace

TEST_CASE("strip packing: squares fill rows across the strip, gaps kept, length as short as the rows", "[pack]") {
    std::vector<std::vector<ChartOutline>> pieces(9, {rectangle(10, 10)});
    StripOptions o;
    o.width = 31.5;
    o.gap = 0.5;
    o.cellsAcross = 630;  // 0.05 per cell: the gap is 10 cells
    const StripResult r = packStrip(pieces, o);
    REQUIRE(r.tooWide.empty());
    // Three 10-wide squares with two 0.5 gaps fit across 31 (and a cell of raster rounding
    // each): three rows of three.
    CHECK(r.length == Approx(31.0).margin(0.2));
    CHECK(r.efficiency == Approx(900.0 / (31.5 * r.length)));
    for (std::size_t i = 0; i < pieces.size(); ++i) {
        const Eigen::Vector2d a = r.pieces[i].offset;
        CHECK(a.x() >= -1e-9);
        CHECK(a.x() + 10.0 <= 31.5 + 1e-9);
        for (std::size_t j = i + 1; j < pieces.size(); ++j) {
            const Eigen::Vector2d b = r.pieces[j].offset;
            const double dx = std::abs(a.x() - b.x()) - 10.0, dy = std::abs(a.y() - b.y()) - 10.0;
            CHECK(std::max(dx, dy) >= 0.5 - 1e-9);  // boxes apart by the gap along one axis at least
        }
    }
}

TEST_CASE("strip packing: the orientation that fits is taken, a piece too wide at every turn is named", "[pack]") {
    // A 40 × 10 bar offered lying and standing on a strip 20 wide: only standing fits.
    std::vector<std::vector<ChartOutline>> pieces = {{rectangle(40, 10), rectangle(10, 40)}};
    StripOptions o;
    o.width = 20.0;
    StripResult r = packStrip(pieces, o);
    REQUIRE(r.tooWide.empty());
    CHECK(r.pieces[0].candidate == 1);
    CHECK(r.length == Approx(40.0).margin(1e-9));
    pieces.push_back({rectangle(25, 5)});
    r = packStrip(pieces, o);
    REQUIRE(r.tooWide.size() == 1);
    CHECK(r.tooWide[0] == 1);
    CHECK(r.neededWidth[0] == Approx(25.0));
}

TEST_CASE("regression: strip packing of long pieces on a narrow strip keeps its raster small", "[pack]") {
    // Two 9 × 10,000 pieces on a strip 10 wide with a gap of 5: the cell was 1/600 of the
    // width, a raster of 600,000 rows per piece and a margin of 150 cells.
    std::vector<std::vector<ChartOutline>> pieces = {{rectangle(9, 1e4)}, {rectangle(9, 1e4)}};
    StripOptions o;
    o.width = 10.0;
    o.gap = 5.0;
    const StripResult r = packStrip(pieces, o);
    REQUIRE(r.tooWide.empty());
    CHECK(r.length >= 2e4 + 5.0 - 1e-6);  // one above the other, the gap between
    CHECK(r.length <= 2e4 + 5.0 + 4 * 1e4 / 2e4 + 1e-6);  // within a few cells of 1e4 / 20,000
}

// Each chart is tested with its margin against the others as they are: the closest charts
// end up one margin apart (and a raster cell or two), not one margin on each side.
TEST_CASE("packing: the raster placement keeps charts one margin apart, not two", "[pack]") {
    const auto charts = lShapes(24);
    PackOptions o;
    o.method = PackMethod::Free;
    o.textureWidth = o.textureHeight = 1024;
    o.marginPixels = 8;
    const double margin = 8.0 / 1024;
    const PackResult r = packCharts(charts, o);
    double closest = 1e300;
    for (int i = 0; i < 24; ++i)
        for (int j = i + 1; j < 24; ++j) closest = std::min(closest, gapBetween(charts[i], charts[j], r, i, j));
    INFO("closest " << closest / margin << " margins, efficiency " << r.efficiency);
    CHECK(closest >= 0.999 * margin);
    CHECK(closest <= 1.7 * margin);  // charts dilated on both sides would sit two margins apart
}

// A strip longer than the square the charts would fill sets its side by its length along an
// axis; with strictness none it lies along the diagonal and the rest fill the corners.
TEST_CASE("atlas packing: a long strip goes along the diagonal where charts turn freely", "[pack]") {
    Model m;
    m.patches.push_back(fixtures::patchOf(
        fixtures::bicubic([](double u, double v) { return Eigen::Vector3d(10.0 * u, 0.5 * v, 0.0); }), "strip"));
    for (int k = 0; k < 12; ++k)
        m.patches.push_back(fixtures::patchOf(fixtures::bicubic([k](double u, double v) {
                                                  return Eigen::Vector3d(3.0 * (k % 4) + u, 5.0 + 3.0 * (k / 4) + v, 0.0);
                                              }),
                                              "square " + std::to_string(k)));
    AtlasOptions o;
    o.charts.strictness = Strictness::None;
    const AtlasResult a = buildAtlas(m, o);
    REQUIRE(a.charts.size() == 13);
    const TextureSurface& t = a.patches[0].texture;
    const Eigen::Vector2d along = t.evaluatePoint(1.0, 0.5) - t.evaluatePoint(0.0, 0.5);
    const double angle = std::atan2(std::abs(along.y()), std::abs(along.x())) * 180.0 / M_PI;
    INFO("strip at " << angle << " degrees, efficiency " << a.packingEfficiency);
    CHECK(std::abs(angle - 45.0) < 3.0);
    // Along an axis the square's side is at least the strip's length: 17 / 10² of it used.
    CHECK(a.packingEfficiency > 0.25);
    // Aligned to a main direction (strictness weak), charts keep their turn.
    o.charts.strictness = Strictness::Weak;
    const AtlasResult w = buildAtlas(m, o);
    const Eigen::Vector2d wa = w.patches[0].texture.evaluatePoint(1.0, 0.5) - w.patches[0].texture.evaluatePoint(0.0, 0.5);
    CHECK(std::min(std::abs(wa.x()), std::abs(wa.y())) < 0.05 * wa.norm());
}

// A strip longer than the first guess at the side, even along the diagonal: every width the
// free placement tried was narrower than the strip at its best turn and failed, and the shelves
// and the horizon packed it. Widths are now at least the strip's need: it lies along the
// diagonal and the squares fill the two triangles beside it.
TEST_CASE("regression: a strip too long for the first guess at the side is placed freely along the diagonal",
          "[pack]") {
    const double length = 10.0, width = 0.5;
    std::vector<ChartOutline> charts(1);
    charts[0].loops = {{{0, 0}, {length, 0}, {length, width}, {0, width}}};
    charts[0].area = length * width;
    for (int k = 0; k < 16; ++k) {
        ChartOutline c;
        c.loops = {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
        c.area = 1.0;
        charts.push_back(c);
    }
    PackOptions o;
    o.allowRotation = true;
    std::vector<double> angle;
    const PackResult r = packTurned(charts, o, 2, nullptr, angle);
    // Along the diagonal the strip needs a side of (length + width) / sqrt(2) (7.42), and the
    // squares fit beside it (each triangle holds 18 of them): efficiency 21 / 7.42² = 0.381 at
    // best, 0.379 placed freely; the horizon's packing of it reached 0.362, and along an axis
    // the side is at least the strip's length (0.21).
    const double diagonalSide = (length + width) / std::sqrt(2.0);
    INFO("efficiency " << r.efficiency);
    CHECK(r.efficiency > 0.97 * 21.0 / (diagonalSide * diagonalSide));
    // Overlap-free with the margin: independent of the packer's raster.
    std::vector<ChartOutline> placed = charts;
    for (std::size_t k = 0; k < placed.size(); ++k)
        for (auto& p : placed[k].loops[0]) p = turned(p, std::cos(angle[k]), std::sin(angle[k]));
    double gap = 1e300;
    for (std::size_t i = 0; i < placed.size(); ++i)
        for (std::size_t j = i + 1; j < placed.size(); ++j)
            gap = std::min(gap, gapBetween(placed[i], placed[j], r, static_cast<int>(i), static_cast<int>(j)));
    CHECK(gap >= 0.9 * o.marginPixels / o.textureWidth);
}

TEST_CASE("packing: a chart that spans the square is turned by 45 degrees where the others fill its corners", "[pack]") {
    // A unit square turned by 45 degrees has a box of side sqrt(2) whose four corners are
    // right isosceles triangles of legs 1/sqrt(2); four a little smaller fit them. Square
    // upright, the triangles go beside it: a side of at least 1.6, efficiency <= 0.67.
    std::vector<ChartOutline> charts(5);
    charts[0].loops = {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
    charts[0].area = 1.0;
    const double leg = 0.6;
    for (int k = 1; k < 5; ++k) {
        charts[k].loops = {{{0, 0}, {leg, 0}, {0, leg}}};
        charts[k].area = 0.5 * leg * leg;
    }
    PackOptions o;
    o.allowRotation = true;
    std::vector<double> angle;
    const PackResult r = packTurned(charts, o, 2, nullptr, angle);
    REQUIRE(angle.size() == 5);
    const double degrees = std::fmod(std::abs(angle[0]) * 180.0 / M_PI, 90.0);
    INFO("square at " << degrees << " degrees, efficiency " << r.efficiency);
    CHECK(std::abs(degrees - 45.0) < 1.0);
    CHECK(r.efficiency > 0.75);
    // Overlap-free with the margin: independent of the packer's raster.
    for (int i = 0; i < 5; ++i)
        for (int j = i + 1; j < 5; ++j) {
            std::vector<ChartOutline> turnedCharts = charts;
            for (int k : {i, j})
                for (auto& p : turnedCharts[k].loops[0]) p = turned(p, std::cos(angle[k]), std::sin(angle[k]));
            CHECK(gapBetween(turnedCharts[i], turnedCharts[j], r, i, j) >= 0.9 * o.marginPixels / o.textureWidth);
        }
}

TEST_CASE("packing: among a few charts the largest is turned every 15 degrees, the tightest kept", "[pack]") {
    // A long bent strip (an L with a short leg) and two small squares: where the strip lies
    // decides the square's side, and no turn of 0 or 45 degrees from its smallest box is its best.
    std::vector<ChartOutline> charts(3);
    charts[0].loops = {{{0, 0}, {4, 0}, {4, 0.4}, {0.4, 0.4}, {0.4, 1.6}, {0, 1.6}}};
    charts[0].area = 4 * 0.4 + 1.2 * 0.4;
    for (int k = 1; k < 3; ++k) {
        charts[k].loops = {{{0, 0}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}}};
        charts[k].area = 0.25;
    }
    PackOptions o;
    o.allowRotation = true;
    std::vector<double> angle;
    const PackResult r = packTurned(charts, o, 2, nullptr, angle);
    double best = 0.0, at = 0.0;
    for (int j = 0; j < 24; ++j) {
        std::vector<ChartOutline> t = charts;
        const double a = j * M_PI / 12;
        for (auto& p : t[0].loops[0]) p = turned(p, std::cos(a), std::sin(a));
        const double e = packCharts(t, o).efficiency;
        if (e > best) {
            best = e;
            at = a;
        }
    }
    INFO("packTurned " << r.efficiency << " at " << angle[0] * 180 / M_PI << " degrees; best single turn " << best
                       << " at " << at * 180 / M_PI);
    CHECK(r.efficiency >= best - 0.01);
}

TEST_CASE("packing no charts, turned freely or not, gives an empty packing", "[pack]") {
    for (bool rotate : {false, true}) {
        PackOptions o;
        o.allowRotation = rotate;
        std::vector<double> angle{1.0};
        const PackResult r = packTurned({}, o, 2, nullptr, angle);
        CHECK(r.charts.empty());
        CHECK(angle.empty());
    }
}

TEST_CASE("UDIM tiles: each chart inside one tile, a margin from its edges and from the others, at one scale", "[pack]") {
    // Many charts, none near a tile's size: the tiles' area, not the largest chart, sets their side.
    const auto charts = lShapes(160);
    double total = 0.0;
    for (const auto& c : charts) total += c.area;
    PackOptions one;
    one.textureWidth = one.textureHeight = 512;
    one.marginPixels = 4;
    const double margin = 4.0 / 512;
    const PackResult single = packCharts(charts, one);
    for (int tiles : {4, 12})
        for (bool rotate : {false, true}) {
            PackOptions o = one;
            o.tiles = tiles;
            o.allowRotation = rotate;
            const PackResult r = packCharts(charts, o);
            INFO("tiles " << tiles << " rotate " << rotate << " efficiency " << r.efficiency);
            std::vector<int> used(tiles, 0);
            for (std::size_t i = 0; i < charts.size(); ++i) {
                const int t = r.charts[i].tile;
                REQUIRE(t >= 0);
                REQUIRE(t < tiles);
                ++used[t];
                if (!rotate) CHECK(r.charts[i].quarterTurns == 0);
                const Eigen::Vector2d corner(t % kTilesPerRow, t / kTilesPerRow);
                for (const auto& l : charts[i].loops)
                    for (const auto& p : l) {
                        const Eigen::Vector2d q = packedPoint(r, static_cast<int>(i), p) - corner;
                        CHECK(q.minCoeff() >= 0.999 * margin);
                        CHECK(q.maxCoeff() <= 1.0 - 0.999 * margin);
                    }
                for (std::size_t j = i + 1; j < charts.size(); ++j)  // (in two tiles: two margins apart, above)
                    if (r.charts[j].tile == t)
                        CHECK(gapBetween(charts[i], charts[j], r, static_cast<int>(i), static_cast<int>(j)) >= 0.999 * margin);
            }
            // Every tile takes charts (they fill the tiles' bottoms side by side first; a tile
            // stays empty only where the largest chart sets the tiles' side).
            CHECK(std::count(used.begin(), used.end(), 0) == 0);
            CHECK(r.efficiency == Approx(total * r.scale * r.scale / tiles).epsilon(1e-9));
            CHECK(r.efficiency > 0.2);
            // One scale for all, and more texels than one tile gives: 4 tiles at least 1.6× the
            // density (2× at the same efficiency), 12 at least 2.5×.
            CHECK(r.scale > (tiles == 4 ? 1.6 : 2.5) * single.scale);
        }
    PackOptions bad = one;
    for (int tiles : {0, kMaxTiles + 1}) {
        bad.tiles = tiles;
        CHECK_THROWS_AS(packCharts(charts, bad), std::invalid_argument);
        CHECK_THROWS_AS(packCharts({}, bad), std::invalid_argument);  // refused with no charts too
    }
}

TEST_CASE("packing: small charts land inside a ring's hole, the ring's box sets the side", "[pack]") {
    // A thin square ring (outer 10, hole 9.2) and four 4 x 4 squares, each larger in area
    // than the ring: placed largest area first the squares leave the ring no room around
    // them; placed largest box first the ring goes down first and the squares fill its hole.
    std::vector<ChartOutline> charts(5);
    charts[0].loops = {{{0, 0}, {10, 0}, {10, 10}, {0, 10}}, {{0.4, 0.4}, {0.4, 9.6}, {9.6, 9.6}, {9.6, 0.4}}};
    charts[0].area = 100 - 9.2 * 9.2;
    for (int k = 1; k < 5; ++k) {
        charts[k].loops = {{{0, 0}, {4, 0}, {4, 4}, {0, 4}}};
        charts[k].area = 16;
    }
    PackOptions o;
    o.textureWidth = o.textureHeight = 1024;
    o.marginPixels = 4;
    const PackResult r = packCharts(charts, o);
    const double margin = 4.0 / 1024;
    const Eigen::Vector2d holeLo = packedPoint(r, 0, {0.4, 0.4}), holeHi = packedPoint(r, 0, {9.6, 9.6});
    const Eigen::Vector2d lo = holeLo.cwiseMin(holeHi), hi = holeLo.cwiseMax(holeHi);
    for (int k = 1; k < 5; ++k) {
        INFO("square " << k << " at " << r.charts[k].lo.transpose() << " .. " << r.charts[k].hi.transpose()
                       << ", hole " << lo.transpose() << " .. " << hi.transpose());
        CHECK((r.charts[k].lo.array() >= lo.array() + 0.999 * margin).all());
        CHECK((r.charts[k].hi.array() <= hi.array() - 0.999 * margin).all());
        for (int j = 0; j < 5; ++j)
            if (j != k) CHECK(gapBetween(charts[k], charts[j], r, k, j) >= 0.999 * margin);
    }
    // The square's side is the ring's with half a raster margin around it.
    CHECK(1.0 / r.scale < 10 * 1.02);
    CHECK(r.efficiency == Approx((100 - 9.2 * 9.2 + 64) / 100).epsilon(0.04));
}

TEST_CASE("packing into a non-square texture: square texels, inside (u,v), apart by the margin in pixels", "[pack]") {
    // On a W x H image a pixel is 1/W of u and 1/H of v: the charts are packed into a
    // rectangle of the image's aspect and stretched onto the unit square by it, so that in
    // pixels every chart is its own outline scaled alike in both directions.
    const auto charts = lShapes(24);
    for (const auto& [w, h] : {std::pair{2048, 512}, std::pair{512, 2048}, std::pair{1000, 700}})
        for (PackMethod method : {PackMethod::Boxes, PackMethod::Horizon, PackMethod::Free})
            for (bool rotate : {false, true})
                for (int tiles : {1, 3}) {
                    if (tiles > 1 && method != PackMethod::Horizon) continue;  // tiles place freely whatever the method
                    PackOptions o;
                    o.method = method;
                    o.allowRotation = rotate;
                    o.textureWidth = w;
                    o.textureHeight = h;
                    o.marginPixels = 6;
                    o.tiles = tiles;
                    const PackResult r = packCharts(charts, o);
                    INFO(w << " x " << h << ", method " << static_cast<int>(method) << ", rotate " << rotate << ", tiles "
                           << tiles << ", efficiency " << r.efficiency);
                    REQUIRE(r.charts.size() == charts.size());
                    const Eigen::Vector2d pixels(w, h);
                    auto px = [&](int k, const Eigen::Vector2d& p) {
                        const Eigen::Vector2d corner(r.charts[k].tile % kTilesPerRow, r.charts[k].tile / kTilesPerRow);
                        return Eigen::Vector2d((packedPoint(r, k, p) - corner).cwiseProduct(pixels));
                    };
                    const double texelsPerUnit = r.scale * std::max(w, h);  // pixels per chart unit
                    double area = 0.0;
                    for (int i = 0; i < static_cast<int>(charts.size()); ++i) {
                        REQUIRE(r.charts[i].tile >= 0);
                        REQUIRE(r.charts[i].tile < tiles);
                        const auto& loop = charts[i].loops[0];
                        for (std::size_t k = 0; k < loop.size(); ++k) {
                            const Eigen::Vector2d q = px(i, loop[k]);
                            CHECK(q.x() >= 0.5 * o.marginPixels * 0.999);
                            CHECK(q.y() >= 0.5 * o.marginPixels * 0.999);
                            CHECK(q.x() <= w - 0.5 * o.marginPixels * 0.999);
                            CHECK(q.y() <= h - 0.5 * o.marginPixels * 0.999);
                            // Square texels: every edge is as many pixels long as its length says.
                            const Eigen::Vector2d a = loop[k], b = loop[(k + 1) % loop.size()];
                            CHECK((px(i, b) - q).norm() == Approx(texelsPerUnit * (b - a).norm()).epsilon(1e-9));
                        }
                        area += charts[i].area;
                        for (int j = i + 1; j < static_cast<int>(charts.size()); ++j) {
                            if (r.charts[j].tile != r.charts[i].tile) continue;
                            double gap = 1e300;
                            for (const auto& p : loop)
                                for (std::size_t k = 0; k < charts[j].loops[0].size(); ++k)
                                    gap = std::min(gap, pointSegment2(px(i, p), px(j, charts[j].loops[0][k]),
                                                                      px(j, charts[j].loops[0][(k + 1) % charts[j].loops[0].size()])));
                            CHECK(gap >= 0.999 * o.marginPixels);
                        }
                    }
                    // The efficiency is the charts' share of the image's pixels.
                    CHECK(r.efficiency == Approx(area * texelsPerUnit * texelsPerUnit / (double(w) * h * tiles)).epsilon(1e-9));
                    // (shelves of boxes pack looser; so do wide charts that may not turn in tiles
                    // four times as tall as wide)
                    CHECK(r.efficiency > (tiles > 1 ? 0.15 : method == PackMethod::Boxes ? 0.28 : 0.45));
                }
}

TEST_CASE("packing into a non-square texture fills it as tightly as a square", "[pack]") {
    // The same charts on a 4:1 image and on a square one: a packer that kept the square
    // and stretched it would leave three quarters of the long image empty.
    const auto charts = lShapes(40);
    PackOptions square, wide;
    square.textureWidth = square.textureHeight = 1024;
    wide.textureWidth = 2048;
    wide.textureHeight = 512;
    const double s = packCharts(charts, square).efficiency, l = packCharts(charts, wide).efficiency;
    INFO("square " << s << ", 4:1 " << l);
    CHECK(l > 0.85 * s);
}

TEST_CASE("packing: the largest charts may turn by half a quarter turn each, the others by quarter turns", "[pack]") {
    // Unit squares standing on a corner: quarter turns keep them diamonds (half their box
    // empty); turned by 45° each lies flat. Only the kAngledCharts largest take the free
    // angle: twelve diamonds, the first eight a little larger.
    std::vector<ChartOutline> charts;
    for (int k = 0; k < 12; ++k) {
        const double r = (k < kAngledCharts ? 1.1 : 1.0) / std::sqrt(2.0);
        ChartOutline c;
        c.loops.push_back({{r, 0}, {0, r}, {-r, 0}, {0, -r}});
        c.area = 2 * r * r;
        charts.push_back(c);
    }
    PackOptions o;
    o.method = PackMethod::Free;
    o.textureWidth = o.textureHeight = 1024;
    o.marginPixels = 4;
    const PackResult quarter = packCharts(charts, o);
    o.freeAngles = 2;
    const PackResult free = packCharts(charts, o);
    INFO("quarter turns " << quarter.efficiency << ", free angles " << free.efficiency);
    CHECK(free.efficiency > quarter.efficiency + 0.04);  // (diamonds interlock a little: 0.60 against 0.66)
    for (int k = 0; k < 12; ++k) {
        CHECK(quarter.charts[k].angle == 0.0);
        if (k >= kAngledCharts) CHECK(free.charts[k].angle == 0.0);
    }
    int flat = 0;
    for (int k = 0; k < kAngledCharts; ++k) {
        // A square turned flat: its box in (u,v) is its own area.
        const Eigen::Vector2d size = free.charts[k].hi - free.charts[k].lo;
        if (std::abs(free.charts[k].angle - M_PI / 4) < 1e-12) {
            ++flat;
            CHECK(size.prod() == Approx(charts[k].area * free.scale * free.scale).epsilon(1e-9));
        }
    }
    CHECK(flat == kAngledCharts);
    // Apart by the margin, wherever they turned; and no free angle without rotation.
    for (int i = 0; i < 12; ++i)
        for (int j = i + 1; j < 12; ++j) CHECK(gapBetween(charts[i], charts[j], free, i, j) >= 0.999 * 4.0 / 1024);
    o.allowRotation = false;
    for (const PackedChart& c : packCharts(charts, o).charts) CHECK(c.angle == 0.0);
}

TEST_CASE("packing: neighbours one margin apart at the side reached, not a margin rounded up to two cells", "[pack]") {
    // 100 unit squares on a 2048 px image with 4 px margins: in a 10 x 10 grid one margin
    // between them gives at most 100 / (10 / (1 - 10 m))^2 = 0.961 (m = 4/2048), gaps of two
    // margins 0.924; the raster's cells, which round each square up, take some 5 % more.
    // (Two-cell margins pack these at 0.85.)
    std::vector<ChartOutline> charts(100);
    for (auto& c : charts) {
        c.loops = {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
        c.area = 1.0;
    }
    PackOptions o;
    o.method = PackMethod::Free;
    o.allowRotation = false;
    const PackResult r = packCharts(charts, o);
    INFO("efficiency " << r.efficiency);
    CHECK(r.efficiency > 0.88);
    CHECK(r.efficiency <= 0.962);
    const double margin = 4.0 / 2048;
    for (int i = 0; i < 100; ++i)
        for (int j = i + 1; j < 100; ++j) CHECK(gapBetween(charts[i], charts[j], r, i, j) >= 0.999 * margin);
}
