#pragma once
// Test fixtures shared by the test files: analytic patches and the optional
// shared data folder (../shared next to the checkout).
#include <cmath>
#include <filesystem>
#include <string>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/shapes.h"

namespace fixtures {

using namespace nurbs_atlas;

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

/// ../shared/data/models/NAME when the shared folder is beside the checkout, else "".
inline std::string sharedModel(const std::string& name) {
    const std::filesystem::path p = std::filesystem::path(NURBS_ATLAS_SOURCE_DIR) / ".." / "shared" / "data" / "models" / name;
    return std::filesystem::exists(p) ? p.string() : std::string();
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

}  // namespace fixtures
