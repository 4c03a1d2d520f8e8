#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "grid_eval.h"
#include "nurbs_atlas/io_blender.h"
#include "nurbs_atlas/shapes.h"

using namespace nurbs_atlas;
using Catch::Matchers::Contains;

namespace {

// Parameters strictly inside knot spans (derivatives jump at interior knots of
// the rational quadratic arcs), a margin h from every knot.
std::vector<double> insideSpans(const std::vector<double>& knots, int order, int count, int per, double margin) {
    std::vector<double> t;
    for (int s = order - 1; s < count; ++s) {
        if (knots[s + 1] <= knots[s]) continue;
        const double a = knots[s] + margin, b = knots[s + 1] - margin;
        for (int i = 0; i < per; ++i) t.push_back(a + (b - a) * (i + 0.5) / per);
    }
    return t;
}

template <class V>
double relErr(const V& a, const V& b, double scale) { return (a - b).norm() / std::max(scale, 1e-300); }

void checkDerivatives(const NurbsSurface& s, double u, double v) {
    const double h = 1e-4;
    const SurfacePoint e = s.evaluate(u, v, 2);
    const SurfacePoint pu = s.evaluate(u + h, v, 2), mu = s.evaluate(u - h, v, 2);
    const SurfacePoint pv = s.evaluate(u, v + h, 2), mv = s.evaluate(u, v - h, 2);
    const double scale1 = std::max(e.du.norm(), e.dv.norm());
    const double scale2 = std::max({e.duu.norm(), e.duv.norm(), e.dvv.norm(), scale1});
    CHECK(relErr(e.du, Eigen::Vector3d((pu.p - mu.p) / (2 * h)), scale1) < 1e-6);
    CHECK(relErr(e.dv, Eigen::Vector3d((pv.p - mv.p) / (2 * h)), scale1) < 1e-6);
    CHECK(relErr(e.duu, Eigen::Vector3d((pu.du - mu.du) / (2 * h)), scale2) < 1e-6);
    CHECK(relErr(e.duv, Eigen::Vector3d((pv.du - mv.du) / (2 * h)), scale2) < 1e-6);
    CHECK(relErr(e.dvv, Eigen::Vector3d((pv.dv - mv.dv) / (2 * h)), scale2) < 1e-6);
}

NurbsSurface sphere() {
    return revolve(arcProfile({0, 0}, 1.0, -M_PI / 2, M_PI / 2), 0.0, 2 * M_PI);
}

}  // namespace

TEST_CASE("rational quadratic quarter circle lies on the circle", "[nurbs]") {
    NurbsCurve2 q;
    q.order = 3;
    q.knots = {0, 0, 0, 1, 1, 1};
    q.points = {{1, 0}, {1, 1}, {0, 1}};
    q.weights = {1, std::sqrt(0.5), 1};
    double worst = 0;
    for (int i = 0; i <= 1000; ++i) {
        const auto e = q.evaluate(i / 1000.0);
        worst = std::max(worst, std::abs(e[0].norm() - 1.0));
        // Tangent is perpendicular to the radius on a circle.
        CHECK(std::abs(e[0].dot(e[1])) < 1e-12 * e[1].norm());
    }
    CHECK(worst < 1e-12);
    CHECK((q.evaluatePoint(1.0) - Eigen::Vector2d(0, 1)).norm() == 0.0);  // exact at the domain end
    CHECK((q.evaluatePoint(0.0) - Eigen::Vector2d(1, 0)).norm() == 0.0);
    // First derivative against central differences.
    const double h = 1e-5;
    for (double t : {0.1, 0.37, 0.5, 0.9}) {
        const Eigen::Vector2d fd = (q.evaluatePoint(t + h) - q.evaluatePoint(t - h)) / (2 * h);
        CHECK(relErr(q.evaluate(t)[1], fd, q.evaluate(t)[1].norm()) < 1e-6);
    }
}

TEST_CASE("full circle arcs of any sweep are exact", "[nurbs][shapes]") {
    for (double sweep : {0.3, M_PI / 2, 2.0, M_PI, 5.0, 2 * M_PI}) {
        const NurbsCurve2 c = circleArc({0.5, -2.0}, 3.0, 0.4, 0.4 + sweep);
        const auto d = c.domain();
        for (int i = 0; i <= 200; ++i) {
            const Eigen::Vector2d p = c.evaluatePoint(d[0] + (d[1] - d[0]) * i / 200.0);
            CHECK(std::abs((p - Eigen::Vector2d(0.5, -2.0)).norm() - 3.0) < 1e-12);
        }
        CHECK((c.evaluatePoint(d[1]) - Eigen::Vector2d(0.5 + 3 * std::cos(0.4 + sweep), -2 + 3 * std::sin(0.4 + sweep)))
                  .norm() < 1e-14);
    }
}

TEST_CASE("rational NURBS sphere lies on the sphere; derivatives match central differences", "[nurbs]") {
    const NurbsSurface s = sphere();
    REQUIRE_NOTHROW(s.validate());
    const auto us = insideSpans(s.knotsU, s.orderU, s.countU, 7, 1e-3);
    const auto vs = insideSpans(s.knotsV, s.orderV, s.countV, 7, 1e-3);
    double worst = 0;
    for (double u : us)
        for (double v : vs) {
            worst = std::max(worst, std::abs(s.evaluatePoint(u, v).norm() - 1.0));
            checkDerivatives(s, u, v);
        }
    CHECK(worst < 1e-12);
    // Also at knots, poles and domain ends: still on the sphere.
    for (double u : {0.0, 1.0, 2.0, 3.0, 4.0})
        for (double v : {0.0, 1.0, 2.0}) CHECK(std::abs(s.evaluatePoint(u, v).norm() - 1.0) < 1e-12);
    // The normal of a unit sphere is its position (outward for this orientation or inward: |dot| = 1).
    const SurfacePoint e = s.evaluate(0.3, 0.7, 1);
    CHECK(std::abs(std::abs(surfaceNormal(e).dot(e.p)) - 1.0) < 1e-12);
}

TEST_CASE("torus and cylinder patches are exact", "[nurbs][shapes]") {
    const NurbsSurface torus = revolve(arcProfile({2.0, 0.0}, 0.5, 0, 2 * M_PI), 0.0, 2 * M_PI);
    const NurbsSurface cyl = revolve(lineProfile(1.5, -1, 1.5, 2), 0.2, 1.7);
    for (int i = 0; i <= 40; ++i)
        for (int j = 0; j <= 40; ++j) {
            const auto du = torus.domainU(), dv = torus.domainV();
            const Eigen::Vector3d p = torus.evaluatePoint(du[0] + (du[1] - du[0]) * i / 40, dv[0] + (dv[1] - dv[0]) * j / 40);
            const double rho = std::hypot(p.x(), p.y());
            CHECK(std::abs(std::hypot(rho - 2.0, p.z()) - 0.5) < 1e-12);
            const auto cu = cyl.domainU(), cv = cyl.domainV();
            const Eigen::Vector3d q = cyl.evaluatePoint(cu[0] + (cu[1] - cu[0]) * i / 40, cv[0] + (cv[1] - cv[0]) * j / 40);
            CHECK(std::abs(std::hypot(q.x(), q.y()) - 1.5) < 1e-12);
        }
    const auto us = insideSpans(torus.knotsU, 3, torus.countU, 3, 1e-3);
    for (double u : us)
        for (double v : us) checkDerivatives(torus, u, v);
}

TEST_CASE("any order 2..10 reproduces linear functions on random knots", "[nurbs]") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (int order = 2; order <= 10; ++order) {
        const int count = order + 5;
        std::vector<double> knots(count + order);
        // Clamped, random non-decreasing interior with one repeated knot.
        for (int i = 0; i < order; ++i) knots[i] = 0.0;
        std::vector<double> inner;
        for (int i = 0; i < count - order; ++i) inner.push_back(U(rng));
        std::sort(inner.begin(), inner.end());
        if (inner.size() >= 2) inner[1] = inner[0];
        for (int i = 0; i < count - order; ++i) knots[order + i] = inner[i];
        for (int i = 0; i < order; ++i) knots[count + i] = 1.0;
        NurbsSurface s;
        s.orderU = order;
        s.orderV = 2;
        s.countU = count;
        s.countV = 2;
        s.knotsU = knots;
        s.knotsV = {0, 0, 1, 1};
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < count; ++i) {
                double greville = 0;
                for (int k = 1; k < order; ++k) greville += knots[i + k];
                greville /= (order - 1);
                s.points.push_back({greville, double(j), 0.0});
            }
        REQUIRE_NOTHROW(s.validate());
        for (int k = 0; k <= 50; ++k) {
            const double u = k / 50.0;
            const SurfacePoint e = s.evaluate(u, 0.25, 2);
            CHECK(e.p.x() == Approx(u).margin(1e-12));
            CHECK(e.p.y() == Approx(0.25).margin(1e-12));
            CHECK(e.du.x() == Approx(1.0).margin(1e-9));
            CHECK(std::abs(e.duu.x()) < 1e-7);
        }
        // Basis: partition of unity, derivatives sum to zero.
        BasisValues b;
        for (int k = 0; k <= 20; ++k) {
            evaluateBasis(knots, order, count, k / 20.0, 2, b);
            double s0 = 0, s1 = 0, s2 = 0;
            for (int i = 0; i < order; ++i) {
                s0 += b.values[0][i];
                s1 += b.values[1][i];
                s2 += b.values[2][i];
            }
            CHECK(s0 == Approx(1.0).margin(1e-13));
            CHECK(std::abs(s1) < 1e-8);
            CHECK(std::abs(s2) < 1e-5 * std::max(1.0, std::abs(b.values[2][0])));
        }
    }
}

TEST_CASE("exact at knots of full multiplicity and at the domain end", "[nurbs]") {
    NurbsSurface s;
    s.orderU = 3;
    s.orderV = 2;
    s.countU = 5;
    s.countV = 2;
    s.knotsU = {0, 0, 0, 1, 1, 2, 2, 2};  // Bezier junction at u=1: full multiplicity (order-1 = C0)
    s.knotsV = {0, 0, 1, 1};
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 5; ++i) s.points.push_back({0.1 * i * i + 0.37, 1.3 * j, std::sin(double(i))});
    s.weights = {1, 2, 0.5, 3, 1, 1, 2, 0.5, 3, 1};
    CHECK(s.evaluatePoint(1.0, 0.0) == s.point(2, 0));
    CHECK(s.evaluatePoint(2.0, 1.0) == s.point(4, 1));
    CHECK(s.evaluatePoint(0.0, 0.0) == s.point(0, 0));
    // Outside the domain is clamped to it.
    CHECK(s.evaluatePoint(2.5, 1.0) == s.point(4, 1));
}

TEST_CASE("findSpan picks the last non-empty span at the domain end", "[nurbs]") {
    const std::vector<double> k = {0, 0, 0, 1, 2, 2, 2};
    CHECK(findSpan(k, 3, 4, 2.0) == 3);
    CHECK(findSpan(k, 3, 4, 1.0) == 3);
    CHECK(findSpan(k, 3, 4, 0.999) == 2);
    CHECK(findSpan(k, 3, 4, 0.0) == 2);
}

TEST_CASE("Blender's knot rule matches the checked examples", "[nurbs][blender]") {
    using V = std::vector<double>;
    CHECK(blenderKnotVector(4, 4, false, false, false) == V{0, 1, 2, 3, 4, 5, 6, 7});
    CHECK(blenderKnotVector(6, 4, false, true, false) == V{0, 0, 0, 0, 1, 2, 3, 3, 3, 3});
    CHECK(blenderKnotVector(7, 3, false, false, true) == V{0, 0, 1, 1, 2, 2, 3, 3, 4, 4});
    CHECK(blenderKnotVector(5, 3, false, true, true) == V{0, 0, 0, 1, 1, 2, 2, 2});
    CHECK(blenderKnotVector(8, 3, true, false, false) == V{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
    CHECK(blenderKnotVector(8, 3, true, true, true) == V{0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6});
}

TEST_CASE("Blender's validity rule", "[nurbs][blender]") {
    CHECK(blenderDirectionProblem(4, 4, false, false, false).empty());
    CHECK(!blenderDirectionProblem(1, 2, false, false, false).empty());
    CHECK(!blenderDirectionProblem(3, 4, false, false, false).empty());
    CHECK(!blenderDirectionProblem(7, 3, true, false, true).empty());  // 7 % 2 != 0
    CHECK(blenderDirectionProblem(8, 3, true, false, true).empty());
    CHECK(!blenderDirectionProblem(3, 3, false, false, true).empty());  // bezier needs n > order
    CHECK(blenderDirectionProblem(3, 3, false, true, true).empty());
}

TEST_CASE("a cyclic Blender spline becomes a closed open surface", "[nurbs][blender]") {
    BlenderSpline sp;
    sp.countU = 8;
    sp.countV = 4;
    sp.orderU = 3;
    sp.orderV = 4;
    sp.cyclicU = true;
    sp.endpointV = true;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            const double a = 2 * M_PI * i / 8;
            sp.points.push_back({std::cos(a) * (1 + 0.1 * j), std::sin(a), 0.5 * j, 1.0 + 0.25 * (i % 3)});
        }
    const NurbsSurface s = surfaceFromBlender(sp, "ring");
    REQUIRE_NOTHROW(s.validate());
    CHECK(s.countU == 10);
    CHECK(s.knotsU.size() == 13u);
    const auto du = s.domainU();
    for (double v : {0.0, 0.3, 1.0}) {
        CHECK((s.evaluatePoint(du[0], v) - s.evaluatePoint(du[1], v)).norm() < 1e-14);
        // C1 across the closure (uniform knots, order 3).
        CHECK((s.evaluate(du[0], v, 1).du - s.evaluate(du[1], v, 1).du).norm() < 1e-12);
    }
}

TEST_CASE("surfaceFromBlender names the spline, the field and the value", "[nurbs][blender]") {
    BlenderSpline sp;
    sp.countU = sp.countV = 4;
    sp.orderU = sp.orderV = 4;
    for (int k = 0; k < 16; ++k) sp.points.push_back({double(k % 4), double(k / 4), 0.0, 1.0});
    sp.points[5].w() = 0.0;
    try {
        surfaceFromBlender(sp, "Surface.001 spline 2");
        FAIL("expected InvalidInput");
    } catch (const InvalidInput& e) {
        const std::string m = e.what();
        CHECK_THAT(m, Contains("Surface.001 spline 2"));
        CHECK_THAT(m, Contains("points[5] (u 1, v 1).weight"));
        CHECK_THAT(m, Contains("weight > 0"));
        CHECK_THAT(m, Contains("found 0"));
    }
    sp.points[5].w() = 1.0;
    sp.points[2].x() = std::nan("");
    CHECK_THROWS_WITH(surfaceFromBlender(sp, "S"), Contains("points[2] (u 2, v 0).co") && Contains("finite"));
    sp.points[2].x() = 2.0;
    sp.orderU = 5;
    CHECK_THROWS_WITH(surfaceFromBlender(sp, "S"), Contains("points/order u") && Contains("at least order = 5"));
}

TEST_CASE("Blender tessellation parameters", "[nurbs][blender]") {
    const auto t = blenderTessellationParameters(4, 4, false, true, false, 2);
    REQUIRE(t.size() == 8u);
    CHECK(t.front() == 0.0);
    CHECK(t.back() == Approx(1.0));
    const auto c = blenderTessellationParameters(8, 3, true, false, false, 1);
    REQUIRE(c.size() == 8u);
    CHECK(c[1] - c[0] == Approx(1.0));  // domain [2, 10] in 8 steps, end excluded
}

TEST_CASE("knot insertion leaves the surface exactly as it was", "[nurbs]") {
    NurbsSurface s = revolve(arcProfile({2.0, 0.0}, 0.7, -M_PI / 2, M_PI / 2), 0.0, M_PI);
    const NurbsSurface before = s;
    insertKnot(s, true, 0.37);
    insertKnot(s, false, 1.5);
    insertKnot(s, false, 1.5);
    insertKnot(s, true, 1.0);  // on an existing knot
    CHECK(s.countU == before.countU + 2);
    CHECK(s.countV == before.countV + 2);
    REQUIRE_NOTHROW(s.validate());
    for (int i = 0; i <= 20; ++i)
        for (int j = 0; j <= 20; ++j) {
            const double u = before.domainU()[1] * i / 20.0, v = before.domainV()[1] * j / 20.0;
            CHECK((s.evaluatePoint(u, v) - before.evaluatePoint(u, v)).norm() < 1e-13);
        }
}

TEST_CASE("derivatives on a grid (grid_eval.h) equal the surface's own evaluation", "[nurbs]") {
    // A rational patch (a torus piece) and a texture of a patch with inserted knots.
    NurbsSurface s = revolve(arcProfile({2.0, 0.0}, 0.7, -1.2, 1.4), 0.3, 2.1);
    insertKnot(s, true, 0.37 * (s.domainU()[0] + s.domainU()[1]));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::vector<double> us = {s.domainU()[0], s.domainU()[1]}, vs = {s.domainV()[0], s.domainV()[1]};
    for (int k = 0; k < 9; ++k) {
        us.push_back(s.domainU()[0] + (s.domainU()[1] - s.domainU()[0]) * U(rng));
        vs.push_back(s.domainV()[0] + (s.domainV()[1] - s.domainV()[0]) * U(rng));
    }
    std::sort(us.begin(), us.end());
    std::vector<char> use(us.size() * vs.size(), 1);
    use[5] = 0;  // a node left out is not visited
    int visited = 0;
    detail::forEachJacobian(s, detail::gridBasis(s.knotsU, s.orderU, s.countU, us),
                            detail::gridBasis(s.knotsV, s.orderV, s.countV, vs), use,
                            [&](std::size_t k, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) {
                                ++visited;
                                CHECK(k != 5);
                                const SurfacePoint p = s.evaluate(us[k % us.size()], vs[k / us.size()], 1);
                                CHECK((du - p.du).norm() <= 1e-12 * (1.0 + p.du.norm()));
                                CHECK((dv - p.dv).norm() <= 1e-12 * (1.0 + p.dv.norm()));
                            });
    CHECK(visited == static_cast<int>(use.size()) - 1);
}
