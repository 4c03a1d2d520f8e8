// Seams between patches (paper §5.5's springs), the exact polygon overlap and the UV
// check the charts stages rely on: analytic fixtures with known answers.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "polygon.h"

using namespace nurbs_atlas;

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

TEST_CASE("polygon intersection area with a limit: exact above it, at most the limit below it",
          "[charts][polygon]") {
    using detail::Region2;
    auto rect = [](double x0, double y0, double x1, double y1) {
        return Region2{{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
    };
    // Two unit squares overlapping on a strip 0.01 wide: 0.01 before shrinking by eps/2 on each
    // side, (0.01 - eps)(1 - eps) after.
    const Region2 a = rect(0, 0, 1, 1), b = rect(0.99, 0, 1.99, 1);
    const double eps = 0.004, exact = (0.01 - eps) * (1.0 - eps);
    CHECK(detail::intersectionArea(a, b, eps) == Approx(exact).epsilon(1e-6));
    // A limit below the unshrunk area: the exact answer.
    CHECK(detail::intersectionArea(a, b, eps, 0.005) == Approx(exact).epsilon(1e-6));
    // A limit at or above it: an answer within the limit, so the overlap is not taken.
    const double limited = detail::intersectionArea(a, b, eps, 0.02);
    CHECK(limited <= 0.02);
    CHECK(limited >= exact * (1.0 - 1e-6));
    // A sliver narrower than eps shrinks to nothing, with or without a limit below its area.
    const Region2 c = rect(0.999, 0, 1.999, 1);
    CHECK(detail::intersectionArea(a, c, eps) == Approx(0.0).margin(1e-12));
    CHECK(detail::intersectionArea(a, c, eps, 1e-4) == Approx(0.0).margin(1e-12));
    CHECK(detail::intersectionArea(a, c, eps, 1e-3) <= 1e-3);
}

// Two walls of a box corner unfolded beside their floor (trj3's faces 94 and 95): rectangles
// of 7.5 × 3 and 3 × 18.5 from one corner, overlapping on 3 × 3 with two sides on one line,
// turned by an angle so that no edge is axis-aligned, their sides sampled with different
// vertices: an area summed from boundary pieces by their distance to the other outline
// gave 0 (or 20.7) where the outlines part.
TEST_CASE("polygon intersection area of outlines sharing two sides from a corner", "[charts][polygon]") {
    using detail::Loop2;
    auto rectangle = [](double w, double h, int nw, int nh, double angle) {
        const Eigen::Rotation2Dd R(angle);
        const Eigen::Vector2d o(36.27, -111.09);
        Loop2 l;
        auto add = [&](double x, double y) { l.push_back(o + R * Eigen::Vector2d(x, y)); };
        for (int k = 0; k < nw; ++k) add(w * k / nw, 0);
        for (int k = 0; k < nh; ++k) add(w, h * k / nh);
        for (int k = 0; k < nw; ++k) add(w * (nw - k) / nw, h);
        for (int k = 0; k < nh; ++k) add(0, h * (nh - k) / nh);
        return l;
    };
    for (double angle : {0.0, 0.01734, -0.3, 1.1}) {
        INFO("angle " << angle);
        const Loop2 floor = rectangle(7.5, 3.0, 8, 8, angle), wall = rectangle(3.0, 18.5, 8, 10, angle);
        for (double eps : {2e-6, 7.5e-6, 1e-4}) {
            INFO("eps " << eps);
            // Each region shrunk by eps/2: the 3 x 3 square less a strip eps/2 along its 12.
            CHECK(detail::intersectionArea({floor}, {wall}, eps) == Approx(9.0 - 6.0 * eps).epsilon(1e-7));
            CHECK(detail::intersectionArea({wall}, {floor}, eps) == Approx(9.0 - 6.0 * eps).epsilon(1e-7));
        }
        // Touching only: the wall turned half round about the corner (one point in common),
        // or moved below the floor (the stretch of the floor's side in common, run opposite ways).
        Loop2 across = wall, below = wall;
        for (auto& p : across) p = 2.0 * floor[0] - p;
        for (auto& p : below) p -= Eigen::Rotation2Dd(angle) * Eigen::Vector2d(0.0, 18.5);
        for (double eps : {2e-6, 1e-4}) {
            CHECK(detail::intersectionArea({floor}, {across}, eps) == Approx(0.0).margin(1e-9));
            CHECK(detail::intersectionArea({floor}, {below}, eps) == Approx(0.0).margin(1e-9));
            CHECK(detail::intersectionArea({below}, {floor}, eps) == Approx(0.0).margin(1e-9));
        }
        // A vertex that is not a number: overlapping, for all one can tell (no throw).
        Loop2 broken = wall;
        broken[3].x() = std::numeric_limits<double>::quiet_NaN();
        CHECK(std::isinf(detail::intersectionArea({floor}, {broken}, 1e-6)));
    }
}

// Many-sided outlines, holes and wiggly borders give the area that clipping convex pieces
// by hand does (Sutherland-Hodgman, exact).
TEST_CASE("polygon intersection area of many-sided outlines equals clipping's", "[charts][polygon]") {
    using detail::Loop2;
    using detail::Region2;
    // Convex A clipped by convex B: the exact intersection polygon.
    auto clipArea = [](const Loop2& a, const Loop2& b) {
        Loop2 out = a;
        for (std::size_t i = 0; i < b.size() && !out.empty(); ++i) {
            const Eigen::Vector2d p = b[i], q = b[(i + 1) % b.size()], d = q - p;
            auto side = [&](const Eigen::Vector2d& x) { return d.x() * (x.y() - p.y()) - d.y() * (x.x() - p.x()); };
            Loop2 in = out;
            out.clear();
            for (std::size_t k = 0; k < in.size(); ++k) {
                const Eigen::Vector2d s = in[k], e = in[(k + 1) % in.size()];
                const double fs = side(s), fe = side(e);
                if (fs >= 0) out.push_back(s);
                if ((fs >= 0) != (fe >= 0)) out.push_back(s + fs / (fs - fe) * (e - s));
            }
        }
        return out.size() < 3 ? 0.0 : detail::signedArea(out);
    };
    auto disc = [](double cx, double cy, double r, int n, double phase) {
        Loop2 l;
        for (int k = 0; k < n; ++k) {
            const double a = 2 * M_PI * (k + phase) / n;
            l.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
        }
        return l;
    };
    for (int trial = 0; trial < 12; ++trial) {
        const double dx = 0.15 * trial, dy = 0.07 * trial;
        const Loop2 a = disc(0, 0, 1, 300 + 17 * trial, 0.0), b = disc(dx, dy, 0.8, 250 + 11 * trial, 0.3);
        INFO("offset " << dx << ", " << dy);
        const double want = clipArea(a, b);
        CHECK(detail::intersectionArea({a}, {b}, 1e-12) == Approx(want).epsilon(1e-9).margin(1e-12));
        CHECK(detail::intersectionArea({b}, {a}, 1e-12) == Approx(want).epsilon(1e-9).margin(1e-12));
        // A ring: the disc with a hole; the overlap is A∩B minus hole∩B (the hole inside A).
        Loop2 hole = disc(0.1, 0, 0.4, 120 + trial, 0.5);
        const double holeArea = clipArea(hole, b);
        std::reverse(hole.begin(), hole.end());
        CHECK(detail::intersectionArea({a, hole}, {b}, 1e-12) ==
              Approx(want - holeArea).epsilon(1e-9).margin(1e-12));
    }
}

// Only the parts of each outline inside the other's box are clipped (intersectionArea cuts
// them to the boxes' common part first): a comb whose teeth leave and re-enter that box, with
// holes inside it and outside it, gives its exact overlap with a bar across the teeth.
TEST_CASE("polygon intersection area of a comb across a bar: the parts outside the boxes' common part do not count",
          "[charts][polygon]") {
    using detail::Loop2;
    Loop2 comb = {{0, 0}, {10, 0}, {10, 1}};
    for (int k = 4; k >= 0; --k) comb.insert(comb.end(), {{2.0 * k + 1, 1}, {2.0 * k + 1, 4}, {2.0 * k, 4}, {2.0 * k, 1}});
    comb.pop_back();  // the last tooth's foot is the first corner's column
    const Loop2 bar = {{-1, 2}, {11, 2}, {11, 3}, {-1, 3}};
    const Loop2 outside = {{4.2, 0.2}, {4.2, 0.8}, {4.8, 0.8}, {4.8, 0.2}};  // a hole in the back, clockwise
    const Loop2 inside = {{0.2, 2.2}, {0.2, 2.8}, {0.8, 2.8}, {0.8, 2.2}};   // a hole in the first tooth
    REQUIRE(detail::signedArea(comb) == Approx(10.0 + 5 * 3.0));
    for (const double turn : {0.0, 0.3}) {
        const Eigen::Rotation2Dd R(turn);
        auto turned = [&](Loop2 l) {
            for (auto& p : l) p = R * p;
            return l;
        };
        const detail::Region2 a = {turned(comb)}, b = {turned(bar)};
        const detail::Region2 holed = {turned(comb), turned(outside), turned(inside)};
        INFO("turned " << turn);
        CHECK(detail::intersectionArea(a, b, 1e-12) == Approx(5.0).epsilon(1e-8));
        CHECK(detail::intersectionArea(b, a, 1e-12) == Approx(5.0).epsilon(1e-8));
        CHECK(detail::intersectionArea(holed, b, 1e-12) == Approx(5.0 - 0.36).epsilon(1e-8));
        CHECK(detail::intersectionArea(b, holed, 1e-12) == Approx(5.0 - 0.36).epsilon(1e-8));
    }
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
    // Regression: a triangle with surface area whose UVs lie on one line within single-precision
    // rounding (trj3's patch 43 in Blender: UV area -1e-10 over edges of 0.006 at u = 0.65)
    // has no orientation there: zero UV area, not flipped. 1e-6 across is still a triangle.
    for (const double across : {-2e-9, 2e-9, -1e-6}) {
        const std::vector<Eigen::Vector3d> p3 = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.1, 0}};
        const std::vector<Eigen::Vector2d> uv3 = {{0.647, 0.46}, {0.659, 0.47}, {0.653, 0.465 + across}};
        c = checkUvLayout(p3, uv3, {{0, 1, 2}}, {0}, {0}, {1});
        INFO("UV height " << across);
        CHECK(c.zeroArea == (std::abs(across) < 1e-8 ? 1 : 0));
        CHECK(c.flipped == (across == -1e-6 ? 1 : 0));
    }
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
    const Model box = filletedBox(2.0, 1.4, 0.8, 0.25, 0.25);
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

