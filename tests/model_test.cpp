#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fixtures.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

using namespace nurbs_atlas;
using Catch::Matchers::Contains;

namespace {

Patch square(const std::string& name) {
    Patch p;
    p.name = name;
    NurbsSurface& s = p.surface;
    s.orderU = s.orderV = 2;
    s.countU = s.countV = 2;
    s.knotsU = s.knotsV = {0, 0, 1, 1};
    s.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    return p;
}

/// The single problem of a one-patch model (as patch 0 of a model where patch 1 is broken).
std::vector<Problem> problemsOf(const Patch& broken) {
    Model m;
    m.patches.push_back(square("good"));
    m.patches.push_back(broken);
    return validate(m);
}

void expectOne(const std::vector<Problem>& problems, const std::string& field, const std::string& expected) {
    REQUIRE(problems.size() >= 1u);
    const Problem& p = problems.front();
    CHECK(p.patch == 1);
    CHECK(p.patchName == "broken");
    CHECK_THAT(p.field, Contains(field));
    CHECK_THAT(p.expected, Contains(expected));
    CHECK(!p.found.empty());
    CHECK_THAT(p.message(), Contains("patch 1 'broken'") && Contains(field));
}

}  // namespace

TEST_CASE("the demo model is valid", "[model]") {
    const auto problems = validate(demoModel());
    for (const auto& p : problems) UNSCOPED_INFO(p.message());
    CHECK(problems.empty());
}

TEST_CASE("bad input: knot count", "[model][bad-input]") {
    Patch p = square("broken");
    p.surface.knotsU = {0, 0, 1};
    expectOne(problemsOf(p), "surface.knotsU", "4 knots (count 2 + order 2)");
    CHECK(problemsOf(p).front().found == "3");
}

TEST_CASE("bad input: decreasing knots", "[model][bad-input]") {
    Patch p = square("broken");
    p.surface.knotsV = {0, 0.5, 0.2, 1};
    expectOne(problemsOf(p), "surface.knotsV[2]", "non-decreasing");
    CHECK(problemsOf(p).front().found == "0.2");
}

TEST_CASE("bad input: order out of range", "[model][bad-input]") {
    Patch p = square("broken");
    p.surface.orderU = 1;
    expectOne(problemsOf(p), "surface.orderU", "order from 2 to");
    p.surface.orderU = kMaxOrder + 1;
    expectOne(problemsOf(p), "surface.orderU", "order from 2 to");
}

TEST_CASE("bad input: NaN and Inf", "[model][bad-input]") {
    Patch p = square("broken");
    p.surface.points[3].z() = std::numeric_limits<double>::quiet_NaN();
    expectOne(problemsOf(p), "surface.points[3] (i=1, j=1)", "finite");
    p = square("broken");
    p.surface.knotsU[3] = std::numeric_limits<double>::infinity();
    expectOne(problemsOf(p), "surface.knotsU[3]", "finite");
    p = square("broken");
    p.surface.weights = {1, 1, std::numeric_limits<double>::infinity(), 1};
    expectOne(problemsOf(p), "surface.weights[2]", "finite weight > 0");
}

TEST_CASE("bad input: weight <= 0", "[model][bad-input]") {
    for (double w : {0.0, -1.0}) {
        Patch p = square("broken");
        p.surface.weights = {1, w, 1, 1};
        expectOne(problemsOf(p), "surface.weights[1] (i=1, j=0)", "weight > 0");
    }
}

TEST_CASE("bad input: zero-area patches", "[model][bad-input]") {
    Patch point = square("broken");
    for (auto& q : point.surface.points) q = {2, 3, 4};
    expectOne(problemsOf(point), "surface", "non-zero area");
    Patch line = square("broken");
    line.surface.points = {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {1, 0, 0}};  // collapsed to a segment
    expectOne(problemsOf(line), "surface", "non-zero area");
}

TEST_CASE("bad input: trim loop not closed", "[model][bad-input]") {
    Patch p = square("broken");
    TrimLoop loop;
    loop.curves.push_back(NurbsCurve2::polyline({{0.1, 0.1}, {0.9, 0.1}, {0.9, 0.9}}));
    loop.curves.push_back(NurbsCurve2::polyline({{0.9, 0.9}, {0.1, 0.85}}));
    p.trims.push_back(loop);
    expectOne(problemsOf(p), "trims[0].curves[1]", "closed loop");
}

TEST_CASE("bad input: self-intersecting trims are refused, naming the loop and the crossing", "[model][bad-input]") {
    // A bow-tie: one loop whose edges cross at (0.5, 0.5).
    Patch bow = square("broken");
    TrimLoop loop;
    loop.curves.push_back(NurbsCurve2::polyline({{0.1, 0.1}, {0.9, 0.9}, {0.9, 0.1}, {0.1, 0.9}, {0.1, 0.1}}));
    bow.trims.push_back(loop);
    const auto p1 = problemsOf(bow);
    expectOne(p1, "trims[0]", "a simple loop");
    CHECK(p1[0].found.find("(0.5, 0.5)") != std::string::npos);
    // A hole reaching out through the outer loop.
    Patch hole = square("broken");
    TrimLoop outer, inner;
    outer.curves.push_back(NurbsCurve2::polyline({{0.1, 0.1}, {0.6, 0.1}, {0.6, 0.9}, {0.1, 0.9}, {0.1, 0.1}}));
    inner.outer = false;
    inner.curves.push_back(NurbsCurve2::polyline({{0.5, 0.3}, {0.5, 0.7}, {0.8, 0.7}, {0.8, 0.3}, {0.5, 0.3}}));
    hole.trims = {outer, inner};
    const auto p2 = problemsOf(hole);
    expectOne(p2, "trims[0]", "a simple loop");
    CHECK(p2[0].found.find("crosses trims[1]") != std::string::npos);
    // A loop that only touches the domain border, and a circle hole inside it, are fine.
    Patch ok = square("fine");
    TrimLoop o2, h2;
    o2.curves.push_back(NurbsCurve2::polyline({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}}));
    h2.outer = false;
    h2.curves.push_back(circleArc({0.5, 0.5}, 0.25, 2 * M_PI, 0.0));
    ok.trims = {o2, h2};
    CHECK(problemsOf(ok).empty());
}

TEST_CASE("bad input: trim loop leaves the domain", "[model][bad-input]") {
    Patch p = square("broken");
    TrimLoop loop;
    loop.curves.push_back(NurbsCurve2::polyline({{0.1, 0.1}, {1.2, 0.1}, {0.9, 0.9}, {0.1, 0.1}}));
    p.trims.push_back(loop);
    expectOne(problemsOf(p), "trims[0].curves[0]", "inside the domain");
}

TEST_CASE("bad input: a broken trim curve is named", "[model][bad-input]") {
    Patch p = square("broken");
    TrimLoop loop;
    NurbsCurve2 c = NurbsCurve2::polyline({{0.1, 0.1}, {0.9, 0.1}, {0.1, 0.1}});
    c.weights = {1, -2, 1};
    loop.curves.push_back(c);
    p.trims.push_back(loop);
    expectOne(problemsOf(p), "trims[0].curves[0].weights[1]", "weight > 0");
}

TEST_CASE("validate reports every problem, not just the first", "[model][bad-input]") {
    Model m;
    Patch a = square("a");
    a.surface.weights = {1, 0, 1, 1};
    Patch b = square("b");
    b.surface.knotsU = {1, 0, 0, 1};
    m.patches = {a, square("fine"), b};
    const auto problems = validate(m);
    REQUIRE(problems.size() == 2u);
    CHECK(problems[0].patch == 0);
    CHECK(problems[1].patch == 2);
    CHECK_THROWS_AS(validateOrThrow(m), InvalidInput);
    CHECK_THROWS_WITH(validateOrThrow(m), Contains("patch 0 'a'") && Contains("patch 2 'b'"));
}

TEST_CASE("surface area by quadrature", "[model]") {
    CHECK(surfaceArea(square("s").surface) == Approx(1.0).epsilon(1e-14));
    const NurbsSurface sphere = revolve(arcProfile({0, 0}, 2.0, -M_PI / 2, M_PI / 2), 0.0, 2 * M_PI);
    CHECK(surfaceArea(sphere, 8) == Approx(4 * M_PI * 4).epsilon(1e-6));
    const NurbsSurface cyl = revolve(lineProfile(1.0, 0.0, 1.0, 3.0), 0.0, M_PI / 2);
    CHECK(surfaceArea(cyl, 8) == Approx(M_PI / 2 * 3).epsilon(1e-8));
}

TEST_CASE("trim inside test and trimmed tessellation", "[model][tessellate]") {
    const Model m = demoModel();
    const Patch& plate = m.patches[5];  // the plate with the hole
    const auto polys = trimPolygons(plate);
    CHECK(insideTrim(polys, {0.05, 0.05}));
    CHECK(!insideTrim(polys, {0.5, 0.5}));  // in the hole
    CHECK(insideTrim(polys, {0.5, 0.1}));
    const Tessellation t = tessellateGrid(m, 8);
    CHECK(t.triangles.size() == t.trianglePatch.size());
    for (std::size_t k = 0; k < t.triangles.size(); ++k) {
        if (t.trianglePatch[k] != 5) continue;
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (int v : t.triangles[k]) c += t.parameters[v] / 3.0;
        CHECK((c - Eigen::Vector2d(0.5, 0.5)).norm() > 0.25 - 1e-9);
    }
    // Every vertex is exactly the surface at its (u,v).
    for (std::size_t v = 0; v < t.positions.size(); v += 17) {
        const Patch& p = m.patches[t.vertexPatch[v]];
        CHECK((p.surface.evaluatePoint(t.parameters[v].x(), t.parameters[v].y()) - t.positions[v]).norm() == 0.0);
    }
}

TEST_CASE("grid parameters nest when the resolution doubles", "[tessellate]") {
    const std::vector<double> k = {0, 0, 0, 0, 0.3, 1, 1, 1, 1};
    const auto a = gridParameters(k, 4, 5, 3), b = gridParameters(k, 4, 5, 6);
    REQUIRE(a.size() == 7u);
    REQUIRE(b.size() == 13u);
    for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i] == Approx(b[2 * i]).margin(1e-15));
}

TEST_CASE("closed patches split into exact pieces at the same (u,v)", "[model][split]") {
    const Model whole = cylinderPatches(0.5, 1.0, 1);  // one rational patch around the full circle
    CHECK(closedDirection(whole.patches[0].surface, true));
    CHECK_FALSE(closedDirection(whole.patches[0].surface, false));
    std::vector<int> origin;
    const Model parts = splitClosedPatches(whole, 4, &origin);
    REQUIRE(parts.patches.size() == 4);
    CHECK(origin == std::vector<int>{0, 0, 0, 0});
    const NurbsSurface& s = whole.patches[0].surface;
    const auto du = s.domainU(), dv = s.domainV();
    for (std::size_t k = 0; k < 4; ++k) {
        const NurbsSurface& q = parts.patches[k].surface;
        REQUIRE_NOTHROW(q.validate());
        const auto qu = q.domainU();
        CHECK(qu[0] == Approx(du[0] + (du[1] - du[0]) * k / 4.0));
        CHECK(qu[1] == Approx(du[0] + (du[1] - du[0]) * (k + 1) / 4.0));
        for (double a : {0.0, 0.13, 0.5, 0.91, 1.0})
            for (double b : {0.0, 0.4, 1.0}) {
                const double u = qu[0] + (qu[1] - qu[0]) * a, v = dv[0] + (dv[1] - dv[0]) * b;
                CHECK((q.evaluatePoint(u, v) - s.evaluatePoint(u, v)).norm() < 1e-12);
            }
    }
    // Open patches and collapsed edges are not closed directions; trimmed patches are kept.
    CHECK_FALSE(closedDirection(demoModel().patches[0].surface, true));
    CHECK(splitClosedPatches(cylinderPatches(0.5, 1.0, 4), 4).patches.size() == 4);
}

TEST_CASE("the quarter-turn rule cuts where the surface has turned a quarter, at any parametrisation", "[model][split]") {
    // A cylinder whose angle runs as 2π u²: the quarter turns are at u = sqrt(k / 4).
    const PointFunction cylinder = [](double u, double v) {
        const double a = 2.0 * M_PI * u * u;
        return Eigen::Vector3d(std::cos(a), std::sin(a), v);
    };
    const std::vector<double> cuts = turnSplits(cylinder, true, {0.0, 1.0, 0.0, 2.0}, 4);
    REQUIRE(cuts.size() == 3);
    for (int k = 1; k <= 3; ++k) CHECK(cuts[k - 1] == Approx(std::sqrt(k / 4.0)).margin(1e-4));
    CHECK(turnSplits(cylinder, false, {0.0, 1.0, 0.0, 2.0}, 4).empty());  // straight along v
    // A sphere: a full turn around, a half turn from pole to pole (the poles, where every
    // u is one point, turn nothing): 4 by 2 pieces, the cut at the equator.
    const PointFunction sphere = [](double u, double v) {
        return Eigen::Vector3d(std::cos(u) * std::cos(v), std::sin(u) * std::cos(v), std::sin(v));
    };
    const ParameterBox box{0.0, 2.0 * M_PI, -M_PI / 2.0, M_PI / 2.0};
    CHECK(turnSplits(sphere, true, box, 4).size() == 3);
    const std::vector<double> equator = turnSplits(sphere, false, box, 4);
    REQUIRE(equator.size() == 1);
    CHECK(equator[0] == Approx(0.0).margin(1e-4));
    // Up to a quarter turn (and a hair over) is one piece; a third of a turn is two.
    CHECK(turnSplits(sphere, true, {0.0, 0.5 * M_PI * 1.005, 0.0, 0.5}, 4).empty());
    CHECK(turnSplits(sphere, true, {0.0, 2.0 * M_PI / 3.0, 0.0, 0.5}, 4).size() == 1);
    CHECK(closedOver(sphere, true, box, 1e-12));
    CHECK_FALSE(closedOver(sphere, false, box, 1e-12));  // its ends are the poles: points
    CHECK_FALSE(closedOver(sphere, true, {0.0, M_PI, -0.5, 0.5}, 1e-12));
}

TEST_CASE("bad input: a patch collapsed to a line (float32 noise and all)", "[model][bad-input]") {
    // Regression (the Blender bad-input catalogue): 16 collinear control points as Blender
    // stores them, in float32, passed the zero-area test and flattened to flipped cells.
    NurbsSurface s = fixtures::bicubic([](double u, double v) {
        const double t = (u + 4.0 * v) / 5.0;
        return Eigen::Vector3d(static_cast<float>(t), static_cast<float>(2.0 * t), static_cast<float>(3.0 * t + 1e-3));
    });
    const auto problems = problemsOf(fixtures::patchOf(s, "broken"));
    expectOne(problems, "surface.points", "spanning a surface");
    CHECK_THAT(problems.front().found, Contains("collapsed"));
    // A thin but real strip (1e-4 of its length wide) stays valid.
    NurbsSurface strip = fixtures::bicubic([](double u, double v) { return Eigen::Vector3d(u, 1e-4 * v, 0.0); });
    CHECK(problemsOf(fixtures::patchOf(strip, "strip")).empty());
}

TEST_CASE("keptDomain: the domain clipped to the outer trim loops' box, holes ignored", "[model]") {
    Patch p = square("kept");
    const auto full = keptDomain(p, trimPolygons(p));
    CHECK(full[0] == p.surface.domainU());
    CHECK(full[1] == p.surface.domainV());
    TrimLoop outer;
    outer.curves.push_back(NurbsCurve2::polyline({{0.2, 0.1}, {0.6, 0.1}, {0.6, 0.7}, {0.2, 0.7}, {0.2, 0.1}}));
    p.trims.push_back(outer);
    TrimLoop hole;  // a hole reaching outside the outer loop's box does not widen it
    hole.outer = false;
    hole.curves.push_back(NurbsCurve2::polyline({{0.3, 0.2}, {0.3, 0.95}, {0.5, 0.95}, {0.5, 0.2}, {0.3, 0.2}}));
    p.trims.push_back(hole);
    const auto kept = keptDomain(p, trimPolygons(p));
    CHECK(kept[0][0] == Approx(0.2));
    CHECK(kept[0][1] == Approx(0.6));
    CHECK(kept[1][0] == Approx(0.1));
    CHECK(kept[1][1] == Approx(0.7));
}

TEST_CASE("a grid of trim tests at once answers as the point test, at polygon vertices too", "[model]") {
    int trimmed = 0, points = 0;
    for (const Model& m : {filletedBox(2.0, 1.4, 0.8, 0.25, 0.25), demoModel()})
        for (const Patch& patch : m.patches) {
            if (!patch.isTrimmed()) continue;
            ++trimmed;
            const auto polys = trimPolygons(patch);
            const auto du = patch.surface.domainU(), dv = patch.surface.domainV();
            std::vector<double> rows, us;
            for (int k = 0; k <= 40; ++k) {
                rows.push_back(dv[0] + (dv[1] - dv[0]) * k / 40.0);
                us.push_back(du[0] + (du[1] - du[0]) * k / 40.0);
            }
            for (const auto& poly : polys)  // rows through vertices, points on them
                for (std::size_t k = 0; k < poly.size(); k += 3) {
                    rows.push_back(poly[k].y());
                    us.push_back(poly[k].x());
                }
            std::sort(us.begin(), us.end());
            const std::vector<char> grid = insideTrimGrid(polys, us, rows);
            for (std::size_t j = 0; j < rows.size(); ++j)
                for (std::size_t i = 0; i < us.size(); ++i, ++points)
                    if ((grid[j * us.size() + i] != 0) != insideTrim(polys, {us[i], rows[j]}))
                        FAIL("differs at (" << us[i] << ", " << rows[j] << ")");
        }
    CHECK(trimmed > 0);
    CHECK(points > 1000);
}
