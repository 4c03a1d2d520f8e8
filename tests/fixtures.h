#pragma once
// Test fixtures shared by the test files: analytic patches and the optional
// shared data folder (../shared next to the checkout).
#include <cmath>

#include <Eigen/SVD>
#include <catch2/catch.hpp>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/io_blender.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

namespace fixtures {

using namespace nurbs_atlas;

/// Of a patch's surface (a 40 × 40 grid over its domain, inside the trim): the area where
/// texture `t`, scaled by 1/scale, keeps the tolerance `tol` (area σ in [1/(1+tol), 1+tol],
/// angle Γ/γ ≤ 1+tol), and the area measured. Independent of the chart code.
inline std::pair<double, double> toleranceArea(const Patch& patch, const TextureSurface& t, double scale, double tol) {
    const auto du = patch.surface.domainU(), dv = patch.surface.domainV();
    const auto polys = patch.isTrimmed() ? trimPolygons(patch, 8) : std::vector<std::vector<Eigen::Vector2d>>{};
    double all = 0.0, in = 0.0;
    const int N = 40;
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
            const double u = du[0] + (du[1] - du[0]) * (i + 0.5) / N, v = dv[0] + (dv[1] - dv[0]) * (j + 0.5) / N;
            if (patch.isTrimmed() && !insideTrim(polys, {u, v})) continue;
            const SurfacePoint p = patch.surface.evaluate(u, v, 1);
            const auto x = t.evaluate(u, v, 1);
            const double dA = p.du.cross(p.dv).norm();
            if (!(dA > 0.0)) continue;
            Eigen::Matrix<double, 3, 2> JS;
            JS << p.du, p.dv;
            Eigen::Matrix2d JT;
            JT << x.du / scale, x.dv / scale;
            all += dA;
            if (!(std::abs(JT.determinant()) > 0.0)) continue;
            const Eigen::JacobiSVD<Eigen::Matrix<double, 3, 2>> svd(JS * JT.inverse());
            const double G = svd.singularValues()[0], g = svd.singularValues()[1];
            if (G * g <= 1 + tol && G * g >= 1 / (1 + tol) && G / g <= 1 + tol) in += dA;
        }
    return {in, all};
}

/// The threshold's promise (charts.h): every chart of several patches keeps at least 95 %
/// of its surface within the tolerance t, besides what its patches' own flattenings
/// (`own`: each patch's texture as fitted to its flattening) already leave outside; 2 %
/// slack for sampling differently from the chart code.
inline void checkChartsWithinTolerance(const Model& model, const std::vector<TextureSurface>& own,
                                       const AtlasResult& a, double t) {
    for (const AtlasChart& c : a.charts) {
        if (c.patches.size() < 2) continue;
        double in = 0.0, all = 0.0, ownOut = 0.0;
        for (int p : c.patches) {
            const auto [i, n] = toleranceArea(model.patches[p], a.patches[p].texture, a.atlasScale, t);
            in += i;
            all += n;
            const auto [oi, on] = toleranceArea(model.patches[p], own[p], 1.0, t);
            ownOut += on - oi;
        }
        INFO("t = " << t << ", chart of " << c.patches.size() << " patches from " << c.patches.front() << ": "
                    << in / all << " of its area within the tolerance, own flattenings " << 1 - ownOut / all);
        CHECK(in / all >= 0.95 - ownOut / all - 0.02);
    }
}

/// Each patch's texture as the atlas fits it to its own flattening.
inline std::vector<TextureSurface> ownTextures(const Model& model) {
    const std::vector<FlattenResult> flats = flattenModel(model);
    std::vector<TextureSurface> out;
    for (std::size_t p = 0; p < flats.size(); ++p) out.push_back(fitTextureSurface(model.patches[p], flats[p]).texture);
    return out;
}

inline Patch patchOf(NurbsSurface s, const std::string& name) {
    Patch p;
    p.surface = std::move(s);
    p.name = name;
    return p;
}

/// A bicubic Bezier surface from a function on [0,1]² sampled at the control net.
template <class F>
NurbsSurface bicubic(F f) {
    NurbsSurface s;
    s.orderU = s.orderV = 4;
    s.countU = s.countV = 4;
    s.knotsU = s.knotsV = {0, 0, 0, 0, 1, 1, 1, 1};
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) s.points.push_back(f(i / 3.0, j / 3.0));
    return s;
}

/// Extrusion along z of a planar cubic curve: a (generalised) cylinder, developable, polynomial.
inline NurbsSurface polynomialCylinder() {
    NurbsSurface s;
    s.orderU = 4;
    s.orderV = 2;
    s.countU = 5;
    s.countV = 2;
    s.knotsU = {0, 0, 0, 0, 0.4, 1, 1, 1, 1};
    s.knotsV = {0, 0, 1, 1};
    const Eigen::Vector2d c[5] = {{0, 0}, {0.5, 0.6}, {1.2, 0.7}, {1.6, 0.1}, {2.0, 0.4}};
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 5; ++i) s.points.push_back({c[i].x(), c[i].y(), 1.5 * j});
    return s;
}

/// Lines from an apex through a planar cubic curve, truncated: a (generalised) cone, developable.
inline NurbsSurface polynomialCone() {
    NurbsSurface s = polynomialCylinder();
    const Eigen::Vector3d apex(1.0, -2.0, 3.0);
    for (int i = 0; i < 5; ++i) {
        const Eigen::Vector3d base = s.points[i];
        s.points[i] = apex + 1.0 * (base - apex);
        s.points[5 + i] = apex + 0.4 * (base - apex);
    }
    return s;
}

/// The warped plane with rational weights: still the same plane, another parameterisation.
inline NurbsSurface rationalPlane() {
    NurbsSurface s = warpedPlane(2.0, 1.0);
    s.weights = {1, 3, 0.5, 1, 2, 1, 1, 0.4, 1, 0.3, 2.5, 1, 1, 1, 1.7, 1};
    return s;
}

inline NurbsSurface cylinderPatch() { return revolve(lineProfile(1.0, 0.0, 1.0, 2.0), 0.0, M_PI / 2); }
inline NurbsSurface conePatch() { return revolve(lineProfile(1.5, 0.0, 0.5, 1.2), 0.3, 0.3 + M_PI / 2); }
inline NurbsSurface sphereOctant() { return revolve(arcProfile({0, 0}, 1.0, 0.0, M_PI / 2), 0.0, M_PI / 2); }
inline NurbsSurface torusPatch() { return revolve(arcProfile({2.0, 0.0}, 0.7, -M_PI / 2, M_PI / 2), 0.0, M_PI / 2); }
inline NurbsSurface saddle() {
    return bicubic([](double x, double y) { return Eigen::Vector3d(x, y, 0.8 * ((x - 0.5) * (x - 0.5) - (y - 0.5) * (y - 0.5))); });
}
/// The hyperbolic paraboloid z = c·(x − ½)(y − ½): a saddle whose straight lines
/// run along the grid's u and v lines (saddle()'s run along its cell diagonals).
inline NurbsSurface hyperbolicParaboloid() {
    return bicubic([](double x, double y) { return Eigen::Vector3d(x, y, 1.6 * (x - 0.5) * (y - 0.5)); });
}
/// The monkey saddle z = c·(a³ − 3ab²) on [−1, 1]²: three valleys, no straight lines on the grid.
inline NurbsSurface monkeySaddle() {
    return bicubic([](double x, double y) {
        const double a = 2 * x - 1, b = 2 * y - 1;
        return Eigen::Vector3d(a, b, 0.3 * (a * a * a - 3 * a * b * b));
    });
}

/// A sphere as Blender's NURBS primitive builds it: cyclic in u (8 points,
/// order 3), endpoint in v with collapsed pole rows (5 rows, order 3).
inline NurbsSurface blenderStyleSphere() {
    BlenderSpline sp;
    sp.countU = 8;
    sp.countV = 5;
    sp.orderU = sp.orderV = 3;
    sp.cyclicU = true;
    sp.endpointV = true;
    const double w = std::sqrt(0.5);
    const double zs[5] = {-1, -1, 0, 1, 1};
    const double rs[5] = {0, 1, 1, 1, 0};
    const double wv[5] = {1, w, 1, w, 1};
    for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 8; ++i) {
            const double a = M_PI / 4 * i;
            const double wu = (i % 2) ? w : 1.0;
            const double r = rs[j] * ((i % 2) ? 1.0 / w : 1.0);
            sp.points.push_back({r * std::cos(a), r * std::sin(a), zs[j], wu * wv[j]});
        }
    return surfaceFromBlender(sp, "blender-style sphere");
}

/// Patch 1 of a four-patch cylinder with its u direction reversed: the same surface,
/// the opposite normal S_u × S_v.
inline Model cylinderWithReversedPatch() {
    Model cyl = cylinderPatches(0.5, 1.0, 4);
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
    return cyl;
}

/// ../shared/data/models/NAME; throws (the test fails, naming the file) when it is not there:
/// the shared models are part of every test run (CI has them).
inline std::string sharedModel(const std::string& name) {
    const std::filesystem::path p = std::filesystem::path(NURBS_ATLAS_SOURCE_DIR) / ".." / "shared" / "data" / "models" / name;
    if (!std::filesystem::exists(p))
        throw std::runtime_error(p.lexically_normal().string() + " not found: the tests need ../shared beside the checkout");
    return p.string();
}

/// Whether the atlas of `model` is the same bit for bit with one and with two threads:
/// every seam state and every texture control point.
inline bool sameAtlasWithOneAndTwoThreads(const Model& model, const AtlasOptions& options = {}) {
    RunContext one(1), two(2);
    const AtlasResult a = buildAtlas(model, options, &one), b = buildAtlas(model, options, &two);
    if (a.seamStates != b.seamStates || a.patches.size() != b.patches.size()) return false;
    for (std::size_t p = 0; p < a.patches.size(); ++p)
        if (a.patches[p].texture.points != b.patches[p].texture.points) return false;
    return true;
}

/// The largest ratio (either way) between a triangle's singular values — of its own map from
/// 3D to UV — and texture `tex`'s at its centroid, by SVDs of the two maps; 1 is exact
/// agreement, infinity a triangle collapsed in 3D.
inline double textureDisagreement(const Tessellation& t, int k, const NurbsSurface& s, const TextureSurface& tex) {
    const auto& T = t.triangles[k];
    Eigen::Matrix<double, 3, 2> E;
    Eigen::Matrix2d F;
    std::array<Eigen::Vector2d, 3> uv;
    for (int c = 0; c < 3; ++c) uv[c] = tex.evaluatePoint(t.parameters[T[c]].x(), t.parameters[T[c]].y());
    E << t.positions[T[1]] - t.positions[T[0]], t.positions[T[2]] - t.positions[T[0]];
    F << uv[1] - uv[0], uv[2] - uv[0];
    if (!(E.col(0).cross(E.col(1)).norm() > 0.0)) return std::numeric_limits<double>::infinity();
    // Each map in an orthonormal frame of its plane (the triangle's; the tangent plane).
    auto inFrame = [](const Eigen::Matrix<double, 3, 2>& A) {
        const Eigen::Vector3d x = A.col(0).normalized();
        const Eigen::Vector3d y = (A.col(1) - A.col(1).dot(x) * x).normalized();
        Eigen::Matrix2d L;
        L << A.col(0).dot(x), A.col(1).dot(x), 0.0, A.col(1).dot(y);
        return L;
    };
    const Eigen::Vector2d triangle = Eigen::JacobiSVD<Eigen::Matrix2d>(F * inFrame(E).inverse()).singularValues();
    const Eigen::Vector2d c = (t.parameters[T[0]] + t.parameters[T[1]] + t.parameters[T[2]]) / 3.0;
    const SurfacePoint S = s.evaluate(c.x(), c.y(), 1);
    const SurfacePointT<2> X = tex.evaluate(c.x(), c.y(), 1);
    Eigen::Matrix<double, 3, 2> JS;
    JS << S.du, S.dv;
    Eigen::Matrix2d JT;
    JT << X.du, X.dv;
    const Eigen::Vector2d texture = Eigen::JacobiSVD<Eigen::Matrix2d>(JT * inFrame(JS).inverse()).singularValues();
    // Turned over: the UVs wind against what the texture does to the (u,v) there.
    const Eigen::Vector2d d1 = t.parameters[T[1]] - t.parameters[T[0]], d2 = t.parameters[T[2]] - t.parameters[T[0]];
    if (F.determinant() * (d1.x() * d2.y() - d1.y() * d2.x()) * JT.determinant() < 0.0)
        return std::numeric_limits<double>::infinity();
    double worst = 1.0;
    for (int i = 0; i < 2; ++i) worst = std::max({worst, triangle[i] / texture[i], texture[i] / triangle[i]});
    return worst;
}

}  // namespace fixtures
