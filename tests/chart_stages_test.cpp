// The stages of buildCharts on their own (native/src/charts/stages.h): analytic inputs
// whose answers are known without running the rest of the pipeline.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "charts/stages.h"
#include "fixtures.h"
#include "nurbs_atlas/texture_fit.h"

using namespace nurbs_atlas;
using fixtures::bicubic;
using fixtures::patchOf;

namespace {

/// The flat square [x0, x0 + 1] × [0, 1] in the plane z = 0, as a bicubic patch.
Patch flatSquare(double x0, const std::string& name) {
    return patchOf(bicubic([&](double u, double v) { return Eigen::Vector3d(x0 + u, v, 0.0); }), name);
}

/// The texture of `patch` mapping each control point (x, y, z) to (sx·x + dx, y).
TextureSurface scaledTexture(const Patch& patch, double sx, double dx = 0.0) {
    std::vector<Eigen::Vector2d> pts;
    for (const auto& p : patch.surface.points) pts.emplace_back(sx * p.x() + dx, p.y());
    return textureLike(patch.surface, pts);
}

ChartResult freshResult(const SeamGraph& g) {
    ChartResult out;
    out.placements.resize(g.boundaries.size());
    out.seamStates.assign(g.seams.size(), SeamState::Sewn);
    for (std::size_t s = 0; s < g.seams.size(); ++s)
        if (g.seams[s].self) out.seamStates[s] = SeamState::CutSelf;
    return out;
}

}  // namespace

TEST_CASE("orientation: a reversed patch is mirrored and the majority keeps its own", "[charts][stages]") {
    const Model cyl = fixtures::cylinderWithReversedPatch();
    const SeamGraph g = buildSeams(cyl);
    ChartResult out = freshResult(g);
    const detail::Orientation o = detail::orientPatches(g, std::vector<int>(4, 1), out);
    CHECK(o.flip == std::vector<int>{1, -1, 1, 1});
    CHECK(out.stats.orientationCuts == 0);
    for (int p = 0; p < 4; ++p) CHECK(o.patchSeams[p].size() == 2);
}

TEST_CASE("orientation: a ring whose orientations cannot agree (a Möbius band) is cut at one seam", "[charts][stages]") {
    const Model cyl = cylinderPatches(0.5, 1.0, 4);
    SeamGraph g = buildSeams(cyl);
    REQUIRE(g.seams.size() == 4);
    g.seams[2].relativeOrientation = -g.seams[2].relativeOrientation;
    ChartResult out = freshResult(g);
    detail::orientPatches(g, std::vector<int>(4, 1), out);
    CHECK(out.stats.orientationCuts == 1);
    int cut = 0;
    for (SeamState s : out.seamStates) cut += s == SeamState::CutOrientation;
    CHECK(cut == 1);
}

TEST_CASE("checks: a patch's share outside the tolerance and its fold-overs, on analytic textures", "[charts][stages]") {
    const Patch sq = flatSquare(0.0, "square");
    const double t = 0.1;
    SECTION("an isometry keeps the tolerance everywhere") {
        const detail::PatchHealth h = detail::patchHealth(sq, scaledTexture(sq, 1.0), 1, t);
        CHECK(h.foldovers == 0);
        CHECK(h.outside == 0.0);
        CHECK(h.within95 == Approx(0.0).margin(1e-9));
    }
    SECTION("a stretch of 1.08 along u keeps t = 0.1, and its level is 0.08") {
        // σ = Γγ = 1/1.08 and Γ/γ = 1.08 for the map from texture to surface.
        const detail::PatchHealth h = detail::patchHealth(sq, scaledTexture(sq, 1.08), 1, t, 0.05);
        CHECK(h.outside == 0.0);
        CHECK(h.outside2 == Approx(1.0));
        CHECK(h.within95 == Approx(0.08).epsilon(1e-9));
    }
    SECTION("a stretch of 1.2 leaves all of it outside") {
        CHECK(detail::patchHealth(sq, scaledTexture(sq, 1.2), 1, t).outside == Approx(1.0));
    }
    SECTION("a mirrored texture folds every sample unless the orientation says it mirrors") {
        const TextureSurface m = scaledTexture(sq, -1.0);
        const detail::PatchHealth folded = detail::patchHealth(sq, m, 1, t);
        CHECK(folded.foldovers > 100);
        const detail::PatchHealth mirrored = detail::patchHealth(sq, m, -1, t);
        CHECK(mirrored.foldovers == 0);
        CHECK(mirrored.outside == 0.0);
    }
}

// Growing retries a failed join once the tolerance reaches what it needs: for a patch
// beyond the tolerance (its own flattening leaves more than 5 % outside), that is the
// least later tolerance at which the test passes, not "unknown".
TEST_CASE("checks: each patch's least passing tolerance, beyond the tolerance or not", "[charts][stages]") {
    Model m;
    m.patches = {flatSquare(0.0, "left"), flatSquare(1.0, "right")};
    const SeamGraph g = buildSeams(m);
    const ChartOptions opt;
    const detail::ChartInputs in{m, g, opt, 1, nullptr};
    detail::RigidPlacement rigid;
    // Flattened with a stretch of 1.08: deviation 0.08 everywhere, beyond t = 0.01.
    rigid.local = {scaledTexture(m.patches[0], 1.08), scaledTexture(m.patches[1], 1.08, 1.0)};
    rigid.rows = detail::springRows(g, rigid.local);
    rigid.incident.assign(2, {});
    rigid.active.assign(g.springs.size(), 1);
    ChartResult out = freshResult(g);
    detail::ChartChecks checks(in, rigid, out.placements, out.stats);
    checks.setTolerance(0.01, {0.02, 0.05, 0.1, 0.2});
    REQUIRE(out.stats.patchesBeyondTolerance == 2);
    std::vector<double> need;
    auto test = [&](double stretch) {
        const std::vector<TextureSurface> tex = {scaledTexture(m.patches[0], stretch),
                                                 scaledTexture(m.patches[1], stretch, stretch)};
        return checks.broken(tex, {{0, 1}}, &need);
    };
    SECTION("a texture that deforms less than the patch's own flattening passes now") {
        CHECK(test(1.07) == std::vector<char>{0, 0});
        CHECK(need == std::vector<double>{0.01, 0.01});
    }
    SECTION("one that deforms more fails until a tolerance the ordinary test passes (0.12 within 0.2)") {
        CHECK(test(1.12) == std::vector<char>{1, 1});
        CHECK(need[0] == 0.2);
        CHECK(need[1] == 0.2);
    }
    SECTION("beyond every later tolerance: never") {
        CHECK(test(1.3) == std::vector<char>{1, 1});
        CHECK(std::isinf(need[0]));
    }
    SECTION("not beyond: the least later tolerance within which it keeps 95 % of its area") {
        checks.setTolerance(0.1, {0.2, 0.5});
        REQUIRE(out.stats.patchesBeyondTolerance == 0);
        CHECK(test(1.3) == std::vector<char>{1, 1});
        CHECK(need[0] == 0.5);
        CHECK(test(1.05) == std::vector<char>{0, 0});
        CHECK(need[0] == 0.1);
    }
}

TEST_CASE("checks: outlines that overlap count, outlines that touch along a seam do not", "[charts][stages]") {
    Model m;
    m.patches = {flatSquare(0.0, "left"), flatSquare(1.0, "right")};
    const SeamGraph g = buildSeams(m);
    REQUIRE(g.seams.size() == 1);
    const ChartOptions opt;
    const detail::ChartInputs in{m, g, opt, 1, nullptr};
    detail::RigidPlacement rigid;
    rigid.local = {scaledTexture(m.patches[0], 1.0), scaledTexture(m.patches[1], 1.0)};
    rigid.rows = detail::springRows(g, rigid.local);
    rigid.incident.assign(2, {});
    rigid.active.assign(g.springs.size(), 1);
    for (int s = 0; s < static_cast<int>(g.springs.size()); ++s) {
        rigid.incident[g.springs[s].a].push_back(s);
        rigid.incident[g.springs[s].b].push_back(s);
    }
    ChartResult out = freshResult(g);
    const detail::ChartChecks checks(in, rigid, out.placements, out.stats);
    CHECK(out.stats.patchesBeyondTolerance == 0);
    const std::vector<std::pair<int, int>> pair = {{0, 1}};
    CHECK(checks.overlapping(rigid.local, pair).empty());
    CHECK(checks.overlapsWithin(rigid.local, {{0, 1}}).empty());
    // The right square moved a quarter onto the left one, their seam not sewn (a sewn seam's
    // gap widens the band within which two outlines count as one seam).
    rigid.active.assign(g.springs.size(), 0);
    const std::vector<TextureSurface> moved = {rigid.local[0], scaledTexture(m.patches[1], 1.0, -0.25)};
    CHECK(checks.overlapping(moved, pair) == pair);
    CHECK(checks.overlapsWithin(moved, {{0, 1}}) == pair);
    // A quarter of the smaller square overlaps: an overlap where a fifth is allowed, none
    // where three tenths are (the growing trials' gross test before relaxing).
    CHECK(checks.overlapping(moved, pair, 1, &rigid.active, 0.2) == pair);
    CHECK(checks.overlapping(moved, pair, 1, &rigid.active, 0.3).empty());
    // Apart: their boxes do not meet.
    const std::vector<TextureSurface> apart = {rigid.local[0], scaledTexture(m.patches[1], 1.0, 0.5)};
    CHECK(checks.overlapping(apart, pair).empty());
}

TEST_CASE("checks: overlaps sought up to a limit are the first ones in the candidates' order", "[charts][stages]") {
    // Twelve unit squares three apart (no seams); the textures of 1 and 7 are moved half onto
    // those of 0 and 6. Of twelve candidate pairs (more than one step of the search), (6, 7)
    // comes fourth and (0, 1) eleventh.
    Model m;
    for (int i = 0; i < 12; ++i) m.patches.push_back(flatSquare(3.0 * i, "square " + std::to_string(i)));
    const SeamGraph g = buildSeams(m);
    REQUIRE(g.seams.empty());
    const ChartOptions opt;
    const detail::ChartInputs in{m, g, opt, 2, nullptr};
    detail::RigidPlacement rigid;
    for (const Patch& p : m.patches) rigid.local.push_back(scaledTexture(p, 1.0));
    rigid.rows = detail::springRows(g, rigid.local);
    rigid.incident.assign(m.patches.size(), {});
    ChartResult out = freshResult(g);
    const detail::ChartChecks checks(in, rigid, out.placements, out.stats);
    std::vector<TextureSurface> tex = rigid.local;
    tex[1] = scaledTexture(m.patches[1], 1.0, -2.5);
    tex[7] = scaledTexture(m.patches[7], 1.0, -2.5);
    const std::vector<std::pair<int, int>> candidates = {{2, 3}, {4, 5}, {8, 9}, {6, 7}, {2, 4},  {3, 5},
                                                         {8, 10}, {9, 11}, {2, 5}, {3, 4}, {0, 1}, {4, 8}};
    using Pairs = std::vector<std::pair<int, int>>;
    CHECK(checks.overlapping(tex, candidates) == Pairs{{6, 7}, {0, 1}});
    CHECK(checks.overlapping(tex, candidates, 1) == Pairs{{6, 7}});
    CHECK(checks.overlapping(tex, candidates, 2) == Pairs{{6, 7}, {0, 1}});
    CHECK(checks.overlapping(rigid.local, candidates, 1).empty());
}

TEST_CASE("the charts are the components of the sewn seams", "[charts][stages]") {
    const Model cyl = cylinderPatches(0.5, 1.0, 4);
    const SeamGraph g = buildSeams(cyl);
    std::vector<SeamState> states(g.seams.size(), SeamState::CutSegmentation);
    CHECK(detail::sewnComponents(g, states) == std::vector<std::vector<int>>{{0}, {1}, {2}, {3}});
    for (std::size_t k = 0; k < g.seams.size(); ++k)
        if ((g.seams[k].a == 0 && g.seams[k].b == 1) || (g.seams[k].a == 2 && g.seams[k].b == 3))
            states[k] = SeamState::Sewn;
    CHECK(detail::sewnComponents(g, states) == std::vector<std::vector<int>>{{0, 1}, {2, 3}});
    states.assign(g.seams.size(), SeamState::Sewn);
    CHECK(detail::sewnComponents(g, states) == std::vector<std::vector<int>>{{0, 1, 2, 3}});
}

TEST_CASE("relaxation: a seam's summed terms are the sum of its springs' outer products", "[charts][stages]") {
    // Σ r rᵀ over a seam's springs, r its spring's residual row on the two patches' control
    // points (side a's row, minus side b's), against the blocks SeamTerms sums once.
    auto check = [](const Model& m) {
        const SeamGraph g = buildSeams(m);
        REQUIRE(!g.seams.empty());
        std::vector<TextureSurface> tex;
        for (const Patch& p : m.patches) tex.push_back(scaledTexture(p, 1.0));
        const detail::SpringRows rows = detail::springRows(g, tex);
        const detail::SeamTerms terms(g, rows);
        for (std::size_t k = 0; k < g.seams.size(); ++k) {
            const Seam& sm = g.seams[k];
            const int na = tex[sm.a].countU * tex[sm.a].countV, nb = tex[sm.b].countU * tex[sm.b].countV;
            const int N = sm.a == sm.b ? na : na + nb;
            Eigen::MatrixXd direct = Eigen::MatrixXd::Zero(N, N), summed = Eigen::MatrixXd::Zero(N, N);
            for (int s : sm.springs) {
                const Spring& sp = g.springs[s];
                Eigen::VectorXd r = Eigen::VectorXd::Zero(N);
                std::vector<std::pair<int, double>> row;
                rows.appendRow(s, true, sp.a == sm.a ? 0 : na, 1.0, row);
                rows.appendRow(s, false, sm.a == sm.b || sp.b == sm.a ? 0 : na, -1.0, row);
                for (const auto& [i, v] : row) r[i] += v;
                direct += r * r.transpose();
            }
            const detail::SeamTerms::Blocks& b = terms.of(static_cast<int>(k));
            for (const auto& e : b.aa) summed(e.row, e.col) += e.value;
            for (const auto& e : b.bb) summed(na + e.row, na + e.col) += e.value;
            for (const auto& e : b.ab) {
                summed(e.row, na + e.col) += e.value;
                summed(na + e.col, e.row) += e.value;
            }
            CHECK(direct.norm() > 0.0);
            CHECK((direct - summed).cwiseAbs().maxCoeff() <= 1e-14 * direct.cwiseAbs().maxCoeff());
        }
    };
    SECTION("two patches side by side") {
        Model m;
        m.patches = {flatSquare(0.0, "left"), flatSquare(1.0, "right")};
        check(m);
    }
    SECTION("a cylinder in two patches (two seams) and in one (a seam of a patch with itself)") {
        check(cylinderPatches(0.5, 1.0, 2));
        const Model one = cylinderPatches(0.5, 1.0, 1);
        const SeamGraph g = buildSeams(one);
        REQUIRE(std::any_of(g.seams.begin(), g.seams.end(), [](const Seam& s) { return s.a == s.b; }));
        check(one);
    }
}

// The fold test skips the quadrature's nodes on knot-span cells proven unable to fold; the proof
// must never pass a cell where the texture folds, or a mirrored one under the wrong orientation.
TEST_CASE("checks: a knot-span cell is proven unable to fold only where no point of it folds", "[charts][stages]") {
    const Patch sq = flatSquare(0.0, "square");  // one bicubic Bézier cell, control points at (i/3, j/3)
    SECTION("an isometry and a mild shear cannot fold; mirrored, only under the mirrored orientation") {
        CHECK(detail::cannotFold(scaledTexture(sq, 1.0), 0, 0, 1.0));
        std::vector<Eigen::Vector2d> sheared;
        for (const auto& p : sq.surface.points) sheared.emplace_back(p.x() + 0.3 * p.y(), p.y());
        CHECK(detail::cannotFold(textureLike(sq.surface, sheared), 0, 0, 1.0));
        CHECK_FALSE(detail::cannotFold(scaledTexture(sq, 1.0), 0, 0, -1.0));
        CHECK_FALSE(detail::cannotFold(scaledTexture(sq, -1.0), 0, 0, 1.0));
        CHECK(detail::cannotFold(scaledTexture(sq, -1.0), 0, 0, -1.0));
    }
    SECTION("an inner control point pulled past its neighbour: the texture folds there, and is not passed") {
        std::vector<Eigen::Vector2d> pts;
        for (const auto& p : sq.surface.points) pts.emplace_back(p.x(), p.y());
        pts[1 * 4 + 1].x() = 4.0;  // (1/3, 1/3) pulled far beyond (2/3, 1/3) and (1, 1/3)
        const TextureSurface t = textureLike(sq.surface, pts);
        // The fold is real: det J_T < 0 somewhere on the cell.
        double least = 1.0;
        for (int j = 1; j < 40; ++j)
            for (int i = 1; i < 40; ++i) {
                const auto e = t.evaluate(i / 40.0, j / 40.0, 1);
                least = std::min(least, e.du.x() * e.dv.y() - e.du.y() * e.dv.x());
            }
        REQUIRE(least < 0.0);
        CHECK_FALSE(detail::cannotFold(t, 0, 0, 1.0));
    }
    SECTION("unequal weights on the cell: not proven (the texture is rational there)") {
        NurbsSurface s = sq.surface;
        s.weights.assign(s.points.size(), 1.0);
        s.weights[5] = 2.0;
        std::vector<Eigen::Vector2d> pts;
        for (const auto& p : s.points) pts.emplace_back(p.x(), p.y());
        CHECK_FALSE(detail::cannotFold(textureLike(s, pts), 0, 0, 1.0));
    }
}
