// Tessellations: collapsed triangles removed, and meshes refined until their triangles
// carry the texture (refineForTexture), checked against the texture's own derivatives.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "fixtures.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

using namespace nurbs_atlas;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A strip bent along its length: S(u,v) = (u, w v, 4 h u (1 - u)) on [0,1]², a parabolic
/// cylinder (developable), and its texture the plan view T(u,v) = (u, w v). A chord of the
/// bend half the strip long misses the surface by h/8, more than the strip is wide: a
/// triangle spanning the strip with its apex across from that chord stands out of the surface.
struct BentStrip {
    double width = 0.05, height = 0.5;
    /// Quadratic along u, linear across: the surface's control points, or their plan view.
    template <int Dim>
    NurbsSurfaceT<Dim> make() const {
        NurbsSurfaceT<Dim> s;
        s.orderU = 3;
        s.orderV = 2;
        s.countU = 3;
        s.countV = 2;
        s.knotsU = {0, 0, 0, 1, 1, 1};
        s.knotsV = {0, 0, 1, 1};
        for (double v : {0.0, 1.0})
            for (int i = 0; i < 3; ++i) {
                const Eigen::Vector3d p(0.5 * i, width * v, i == 1 ? 2.0 * height : 0.0);
                s.points.push_back(p.head<Dim>());
            }
        return s;
    }
    NurbsSurface surface() const { return make<3>(); }
    TextureSurface texture() const { return make<2>(); }
};

/// Patch `patch` meshed over u ∈ [0,1] between the rows v0 and v1, with `n` segments along
/// u on a row at u = k/n and, on a `staggered` row, nodes half a segment along: long triangles
/// spanning the strip, each with its apex across from the middle of a segment (as a mesher
/// leaves them), counter-clockwise in (u,v).
void addStripMesh(Tessellation& t, const NurbsSurface& s, int patch, double v0, bool staggered0, double v1,
                  bool staggered1, int n) {
    auto row = [&](double v, bool staggered) {
        std::vector<int> ids;
        std::vector<double> us;
        if (staggered) {
            us.push_back(0.0);
            for (int k = 0; k < n; ++k) us.push_back((k + 0.5) / n);
            us.push_back(1.0);
        } else {
            for (int k = 0; k <= n; ++k) us.push_back(static_cast<double>(k) / n);
        }
        for (double u : us) {
            ids.push_back(static_cast<int>(t.positions.size()));
            t.parameters.emplace_back(u, v);
            t.positions.push_back(s.evaluatePoint(u, v));
            t.vertexPatch.push_back(patch);
        }
        return std::make_pair(ids, us);
    };
    const auto [b, bu] = row(v0, staggered0);
    const auto [top, tu] = row(v1, staggered1);
    std::size_t i = 0, j = 0;
    while (i + 1 < b.size() || j + 1 < top.size()) {
        if (j + 1 == top.size() || (i + 1 < b.size() && bu[i + 1] <= tu[j + 1])) {
            t.triangles.push_back({b[i], b[i + 1], top[j]});
            ++i;
        } else {
            t.triangles.push_back({b[i], top[j + 1], top[j]});
            ++j;
        }
        t.trianglePatch.push_back(patch);
    }
}

double uvArea(const Tessellation& t, int patch) {
    double a = 0.0;
    for (std::size_t k = 0; k < t.triangles.size(); ++k) {
        if (t.trianglePatch[k] != patch) continue;
        const auto& T = t.triangles[k];
        const Eigen::Vector2d x = t.parameters[T[1]] - t.parameters[T[0]], y = t.parameters[T[2]] - t.parameters[T[0]];
        a += 0.5 * (x.x() * y.y() - x.y() * y.x());
    }
    return a;
}

/// Edges of `patch` used by one of its triangles only, as pairs of positions (sorted).
std::set<std::array<double, 6>> borderEdges(const Tessellation& t, int patch) {
    std::map<std::pair<int, int>, int> uses;
    for (std::size_t k = 0; k < t.triangles.size(); ++k)
        if (t.trianglePatch[k] == patch)
            for (int c = 0; c < 3; ++c) {
                const int a = t.triangles[k][c], b = t.triangles[k][(c + 1) % 3];
                ++uses[{std::min(a, b), std::max(a, b)}];
            }
    std::set<std::array<double, 6>> out;
    for (const auto& [e, n] : uses) {
        if (n != 1) continue;
        std::array<double, 3> p{t.positions[e.first].x(), t.positions[e.first].y(), t.positions[e.first].z()},
            q{t.positions[e.second].x(), t.positions[e.second].y(), t.positions[e.second].z()};
        if (q < p) std::swap(p, q);
        out.insert({p[0], p[1], p[2], q[0], q[1], q[2]});
    }
    return out;
}

}  // namespace

TEST_CASE("a sphere's grid keeps no triangle collapsed at its poles, and loses no surface", "[tessellate]") {
    Model m;
    Patch p;
    p.name = "lune";
    p.surface = revolve(arcProfile({0, 0}, 1.0, -0.5 * kPi, 0.5 * kPi), 0.0, 0.5 * kPi);
    m.patches.push_back(p);
    const Tessellation t = tessellateGrid(m, 8);
    double area = 0.0;
    for (const auto& T : t.triangles) {
        const Eigen::Vector3d &a = t.positions[T[0]], &b = t.positions[T[1]], &c = t.positions[T[2]];
        CHECK((a - b).norm() > 1e-6);
        CHECK((b - c).norm() > 1e-6);
        CHECK((c - a).norm() > 1e-6);
        area += 0.5 * (b - a).cross(c - a).norm();
    }
    // A quarter of the unit sphere: π, less the chords' shortfall at 16 × 16 segments.
    CHECK(area == Approx(kPi).epsilon(0.01));
    CHECK(area < kPi);
}

TEST_CASE("refinement: a strip bent across its length ends with every triangle agreeing with its texture",
          "[tessellate][refine]") {
    const BentStrip strip;
    Model m;
    Patch p;
    p.name = "bent strip";
    p.surface = strip.surface();
    m.patches.push_back(p);
    const TextureSurface tex = strip.texture();
    Tessellation t;
    addStripMesh(t, p.surface, 0, 0.0, true, 1.0, false, 2);
    double before = 1.0;
    for (std::size_t k = 0; k < t.triangles.size(); ++k)
        before = std::max(before, fixtures::textureDisagreement(t, static_cast<int>(k), p.surface, tex));
    REQUIRE(before > 2.0);  // the chords stand out of the surface by more than the strip's width

    TextureRefineOptions o;
    o.tolerance = 0.02;
    const std::size_t vertices = t.positions.size();
    const int added = refineForTexture(t, m, {tex}, o);
    CHECK(added == static_cast<int>(t.positions.size() - vertices));
    CHECK(added > 0);
    double after = 1.0;
    for (std::size_t k = 0; k < t.triangles.size(); ++k) {
        after = std::max(after, fixtures::textureDisagreement(t, static_cast<int>(k), p.surface, tex));
        const auto& T = t.triangles[k];
        const Eigen::Vector2d x = t.parameters[T[1]] - t.parameters[T[0]], y = t.parameters[T[2]] - t.parameters[T[0]];
        CHECK(x.x() * y.y() - x.y() * y.x() > 0.0);  // still counter-clockwise in (u,v)
    }
    // Each flip or split must leave the triangles it makes better than it found them, so a
    // corner triangle no single change improves may stay above the tolerance, within 10 %.
    CHECK(after <= 1.1);
    // The mesh covers the same domain, and every vertex lies on the surface at its (u,v).
    CHECK(uvArea(t, 0) == Approx(1.0).epsilon(1e-12));
    for (std::size_t v = 0; v < t.positions.size(); ++v)
        CHECK((t.positions[v] - p.surface.evaluatePoint(t.parameters[v].x(), t.parameters[v].y())).norm() < 1e-12);
}

TEST_CASE("refinement: a border between two patches is split on both sides at one point, on any thread count",
          "[tessellate][refine]") {
    const BentStrip strip;
    Model m;
    for (const char* name : {"lower", "upper"}) {
        Patch p;
        p.name = name;
        p.surface = strip.surface();
        m.patches.push_back(p);
    }
    const TextureSurface tex = strip.texture();
    Tessellation t;
    addStripMesh(t, m.patches[0].surface, 0, 0.0, true, 0.5, false, 2);
    addStripMesh(t, m.patches[1].surface, 1, 0.5, false, 1.0, true, 2);
    auto along = [](const std::set<std::array<double, 6>>& edges, double y) {
        std::set<std::array<double, 6>> out;
        for (const auto& e : edges)
            if (std::abs(e[1] - y) < 1e-12 && std::abs(e[4] - y) < 1e-12) out.insert(e);
        return out;
    };
    const double y = 0.5 * strip.width;
    const auto shared = along(borderEdges(t, 0), y);
    REQUIRE(shared.size() == 2);
    REQUIRE(shared == along(borderEdges(t, 1), y));

    Tessellation one = t, two = t;
    TextureRefineOptions o;
    o.threads = 1;
    CHECK(refineForTexture(one, m, {tex, tex}, o) > 0);
    o.threads = 2;
    refineForTexture(two, m, {tex, tex}, o);
    CHECK(one.triangles == two.triangles);
    CHECK(one.positions == two.positions);
    CHECK(one.parameters == two.parameters);
    // The shared border was split, at the same points on both sides (no crack); so were the free ones.
    const auto lower = along(borderEdges(one, 0), y), upper = along(borderEdges(one, 1), y);
    CHECK(lower.size() > shared.size());
    CHECK(lower == upper);
    CHECK(along(borderEdges(one, 0), 0.0).size() > along(borderEdges(t, 0), 0.0).size());
    for (int patch = 0; patch < 2; ++patch) CHECK(uvArea(one, patch) == Approx(0.5).epsilon(1e-12));

    // Refining the lower patch only leaves the upper one exactly as it was, and so the
    // border they share, which the upper one does not take a split of.
    Tessellation lowerOnly = t;
    o.patches = {0};
    refineForTexture(lowerOnly, m, {tex, tex}, o);
    std::vector<std::array<int, 3>> upperBefore, upperAfter;
    for (std::size_t k = 0; k < t.triangles.size(); ++k)
        if (t.trianglePatch[k] == 1) upperBefore.push_back(t.triangles[k]);
    for (std::size_t k = 0; k < lowerOnly.triangles.size(); ++k)
        if (lowerOnly.trianglePatch[k] == 1) upperAfter.push_back(lowerOnly.triangles[k]);
    CHECK(upperAfter == upperBefore);
    CHECK(along(borderEdges(lowerOnly, 0), y) == shared);
    CHECK(along(borderEdges(lowerOnly, 0), 0.0).size() > along(borderEdges(t, 0), 0.0).size());
}

TEST_CASE("refinement: a sliver whose corners lie on a cone's generator is flipped away, its neighbour split at "
          "its middle corner", "[tessellate][refine]") {
    // A flat cone: the apex at the origin for v = 0 (both corners there: an edge collapsed to
    // a point), the base from (-1, 2) to (1, 2) at v = 1; its texture the plan view, so that
    // every proper triangle carries it exactly. Generators are the lines u = const.
    Model m;
    Patch p;
    p.name = "flat cone";
    p.surface = bilinearSurface({0, 0, 0}, {0, 0, 0}, {-1, 2, 0}, {1, 2, 0});
    m.patches.push_back(p);
    TextureSurface tex;
    tex.orderU = tex.orderV = 2;
    tex.countU = tex.countV = 2;
    tex.knotsU = tex.knotsV = {0, 0, 1, 1};
    tex.points = {{0, 0}, {0, 0}, {-1, 2}, {1, 2}};
    // As Open CASCADE meshes a cone: apex nodes at several u, and a triangle (X, B, A) whose
    // corners A and B lie on the generator u = 0.5 and X at the apex: on one line in 3D,
    // though not in (u,v).
    Tessellation t;
    const std::vector<Eigen::Vector2d> uv{{0.0, 0.0}, {0.6, 0.0}, {1.0, 0.0}, {0.5, 0.5}, {0.5, 1.0}, {0.0, 1.0}, {1.0, 1.0}};
    for (const Eigen::Vector2d& q : uv) {
        t.parameters.push_back(q);
        t.positions.push_back(p.surface.evaluatePoint(q.x(), q.y()));
        t.vertexPatch.push_back(0);
    }
    enum { XL, X, XR, A, B, L, R };
    t.triangles = {{X, B, A}, {XL, X, A}, {XL, A, L}, {A, B, L}, {X, R, B}, {X, XR, R}};
    t.trianglePatch.assign(t.triangles.size(), 0);
    auto area3 = [&](const std::array<int, 3>& T) {
        return 0.5 * (t.positions[T[1]] - t.positions[T[0]]).cross(t.positions[T[2]] - t.positions[T[0]]).norm();
    };
    REQUIRE(area3(t.triangles[0]) < 1e-15);  // the sliver
    REQUIRE(uvArea(t, 0) == Approx(1.0));

    CHECK(refineForTexture(t, m, {tex}) == 0);  // a flip: no vertex added
    REQUIRE(t.triangles.size() == 6);
    std::set<std::array<int, 3>> got;
    double area = 0.0;
    for (const auto& T : t.triangles) {
        const Eigen::Vector2d x = t.parameters[T[1]] - t.parameters[T[0]], y = t.parameters[T[2]] - t.parameters[T[0]];
        CHECK(x.x() * y.y() - x.y() * y.x() > 0.0);  // counter-clockwise in (u,v)
        area += area3(T);
        // Every triangle with surface under it, but the two at the apex whose edge collapses.
        const bool pole = (T[0] == XL || T[1] == XL || T[2] == XL || T[0] == XR || T[1] == XR || T[2] == XR) &&
                          (T[0] == X || T[1] == X || T[2] == X);
        if (!pole) CHECK(area3(T) > 1e-3);
        std::array<int, 3> r = T;
        std::rotate(r.begin(), std::min_element(r.begin(), r.end()), r.end());
        got.insert(r);
    }
    // The flip of the sliver's longest edge X–B: (X, R, B) split at A into (X, R, A) and (A, R, B).
    CHECK(got.count({X, R, A}) == 1);
    CHECK(got.count({A, R, B}) == 1);
    CHECK(area == Approx(2.0).epsilon(1e-12));  // the cone's triangle, (base 2 × height 2) / 2
    CHECK(uvArea(t, 0) == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("refinement leaves a mesh that already carries its texture exactly as it was", "[tessellate][refine]") {
    Model m;
    Patch p;
    p.name = "plane";
    p.surface = bilinearSurface({0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {2, 1, 0});
    m.patches.push_back(p);
    TextureSurface tex;
    tex.orderU = tex.orderV = 2;
    tex.countU = tex.countV = 2;
    tex.knotsU = tex.knotsV = {0, 0, 1, 1};
    tex.points = {{0, 0}, {0.2, 0}, {0, 0.1}, {0.2, 0.1}};  // the plane at a tenth of its size
    Tessellation t = tessellateGrid(m, 6);
    const Tessellation before = t;
    CHECK(refineForTexture(t, m, {tex}) == 0);
    CHECK(t.triangles == before.triangles);
    CHECK(t.positions == before.positions);
    CHECK_THROWS_WITH(refineForTexture(t, m, {}), Catch::Matchers::Contains("one texture per patch"));
}
