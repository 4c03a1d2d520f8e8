#include "nurbs_atlas/uv_check.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/Geometry>

namespace nurbs_atlas {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

using Poly = std::vector<Eigen::Vector2d>;

/// Clips convex polygon `p` by the half-plane left of edge a→b.
Poly clip(const Poly& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    Poly out;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d& c = p[i];
        const Eigen::Vector2d& d = p[(i + 1) % n];
        const double sc = cross(b - a, c - a), sd = cross(b - a, d - a);
        if (sc >= 0) out.push_back(c);
        if ((sc >= 0) != (sd >= 0)) out.push_back(c + (d - c) * (sc / (sc - sd)));
    }
    return out;
}

double area(const Poly& p) {
    double s = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) s += cross(p[i], p[(i + 1) % p.size()]);
    return 0.5 * s;
}

/// Area of the intersection of two triangles (either orientation).
double triangleOverlap(std::array<Eigen::Vector2d, 3> a, std::array<Eigen::Vector2d, 3> b) {
    if (cross(a[1] - a[0], a[2] - a[0]) < 0) std::swap(a[1], a[2]);
    if (cross(b[1] - b[0], b[2] - b[0]) < 0) std::swap(b[1], b[2]);
    Poly p(a.begin(), a.end());
    for (int k = 0; k < 3 && !p.empty(); ++k) p = clip(p, b[k], b[(k + 1) % 3]);
    return p.size() < 3 ? 0.0 : std::abs(area(p));
}

/// The layout being checked, and what every test reads of it.
struct Layout {
    const std::vector<Eigen::Vector3d>& positions;
    const std::vector<Eigen::Vector2d>& uvs;
    const std::vector<std::array<int, 3>>& triangles;
    const std::vector<int>& trianglePatch;
    const std::vector<int>& patchChart;
    const UvCheckOptions& options;
    std::vector<double> signedUv;  ///< per triangle: its signed UV area
    std::vector<double> area3;     ///< per triangle: its surface area
    double degenerate3 = 0.0;      ///< surface area below which a triangle has no orientation
    Eigen::Vector2d lo, hi;        ///< the UVs' box
};

/// Per triangle its signed UV area and its surface area; the UVs' box; the total UV area.
void measureAreas(Layout& L, UvCheck& r) {
    const long nt = static_cast<long>(L.triangles.size());
    L.signedUv.resize(nt);
    L.area3.resize(nt);
    double total3 = 0.0;
    L.lo = Eigen::Vector2d::Constant(1e300);
    L.hi = -L.lo;
    for (long t = 0; t < nt; ++t) {
        const auto& T = L.triangles[t];
        const auto& uv = L.uvs;
        const double a = 0.5 * cross(uv[T[1]] - uv[T[0]], uv[T[2]] - uv[T[0]]);
        const auto& x = L.positions;
        const double a3 = 0.5 * (x[T[1]] - x[T[0]]).cross(x[T[2]] - x[T[0]]).norm();
        L.signedUv[t] = a;
        L.area3[t] = a3;
        total3 += a3;
        r.uvArea += std::abs(a);
        for (int k = 0; k < 3; ++k) {
            L.lo = L.lo.cwiseMin(uv[T[k]]);
            L.hi = L.hi.cwiseMax(uv[T[k]]);
        }
    }
    // Slivers (cornetta: a triangle of 7e-8 of the mean area along a trim, its nodes 5e-6
    // outside the domain, UV area -1e-14) and a pole's triangles have no orientation.
    L.degenerate3 = nt > 0 ? L.options.sliverFraction * total3 / static_cast<double>(nt) : 0.0;
}

/// Orientation, on triangles with surface area: flipped against their patch's sign, or of
/// zero UV area.
void countOrientation(const Layout& L, const std::vector<int>& patchSign, UvCheck& r) {
    for (long t = 0; t < static_cast<long>(L.triangles.size()); ++t) {
        if (!(L.area3[t] > L.degenerate3)) continue;
        const auto& T = L.triangles[t];
        const double a = L.signedUv[t];
        // An area within what rounding its corners to single precision (Blender's UV layers)
        // can change has no orientation: zero (a triangle that collapses in UV).
        double perimeter = 0.0, magnitude = 1.0;
        for (int k = 0; k < 3; ++k) {
            perimeter += (L.uvs[T[(k + 1) % 3]] - L.uvs[T[k]]).norm();
            magnitude = std::max(magnitude, L.uvs[T[k]].cwiseAbs().maxCoeff());
        }
        if (std::abs(a) <= 0.5 * perimeter * magnitude * 0x1p-23) ++r.zeroArea;
        else if (a * patchSign[L.trianglePatch[t]] < 0.0) ++r.flipped;
    }
}

/// Overlapping triangle pairs that share no vertex, within and between charts, and the
/// patches they belong to: a uniform grid over UV space, cell ~ mean triangle size.
void countOverlaps(const Layout& L, UvCheck& r) {
    const long nt = static_cast<long>(L.triangles.size());
    if (nt > 0) {
        const auto& uvs = L.uvs;
        const auto& triangles = L.triangles;
        const Eigen::Vector2d lo = L.lo;
        const double cell = std::max(std::sqrt(r.uvArea / nt) * 2.0, 1e-12 * (L.hi - lo).norm() + 1e-300);
        auto key = [&](long x, long y) { return x * 1000003L + y; };
        std::unordered_map<long, std::vector<long>> grid;
        auto range = [&](long t, long& x0, long& x1, long& y0, long& y1) {
            Eigen::Vector2d a = uvs[triangles[t][0]], b = a;
            for (int k = 1; k < 3; ++k) {
                a = a.cwiseMin(uvs[triangles[t][k]]);
                b = b.cwiseMax(uvs[triangles[t][k]]);
            }
            x0 = static_cast<long>(std::floor((a.x() - lo.x()) / cell));
            x1 = static_cast<long>(std::floor((b.x() - lo.x()) / cell));
            y0 = static_cast<long>(std::floor((a.y() - lo.y()) / cell));
            y1 = static_cast<long>(std::floor((b.y() - lo.y()) / cell));
        };
        for (long t = 0; t < nt; ++t) {
            long x0, x1, y0, y1;
            range(t, x0, x1, y0, y1);
            if ((x1 - x0 + 1) * (y1 - y0 + 1) > 4096) continue;  // a sliver across the atlas: skip rather than stall
            for (long x = x0; x <= x1; ++x)
                for (long y = y0; y <= y1; ++y) grid[key(x, y)].push_back(t);
        }
        std::vector<long> seen(nt, -1);
        const double degenerate = 1e-12 * r.uvArea / static_cast<double>(nt);
        for (long t = 0; t < nt; ++t) {
            long x0, x1, y0, y1;
            range(t, x0, x1, y0, y1);
            const auto& T = triangles[t];
            const std::array<Eigen::Vector2d, 3> A{uvs[T[0]], uvs[T[1]], uvs[T[2]]};
            for (long x = x0; x <= x1; ++x)
                for (long y = y0; y <= y1; ++y) {
                    auto it = grid.find(key(x, y));
                    if (it == grid.end()) continue;
                    for (long u : it->second) {
                        if (u <= t || seen[u] == t) continue;
                        seen[u] = t;
                        const auto& U = triangles[u];
                        bool shares = false;
                        for (int i = 0; i < 3; ++i)
                            for (int j = 0; j < 3; ++j) shares |= T[i] == U[j];
                        if (shares) continue;
                        const double ov = triangleOverlap(A, {uvs[U[0]], uvs[U[1]], uvs[U[2]]});
                        // Degenerate triangles (zero area in UV or on the surface) cover nothing.
                        const double smaller = std::min(std::abs(L.signedUv[t]), std::abs(L.signedUv[u]));
                        if (!(smaller > degenerate) || !(ov > L.options.overlapFraction * smaller)) continue;
                        if (!(L.area3[t] > L.degenerate3) || !(L.area3[u] > L.degenerate3)) continue;  // a pole's triangle
                        const int pt = L.trianglePatch[t], pu = L.trianglePatch[u];
                        if (L.patchChart[pt] == L.patchChart[pu]) ++r.overlapsWithinCharts;
                        else ++r.overlapsBetweenCharts;
                        r.overlappingPatches.push_back({std::min(pt, pu), std::max(pt, pu)});
                    }
                }
        }
    }
    std::sort(r.overlappingPatches.begin(), r.overlappingPatches.end());
    r.overlappingPatches.erase(std::unique(r.overlappingPatches.begin(), r.overlappingPatches.end()),
                               r.overlappingPatches.end());
}

/// Seams: vertices of different patches of one chart at one 3D point, on an edge both share;
/// how many such pairs, and their widest gap in UV.
void measureSeams(const Layout& L, UvCheck& r) {
    const auto& positions = L.positions;
    const auto& triangles = L.triangles;
    const auto& trianglePatch = L.trianglePatch;
    const long nt = static_cast<long>(triangles.size());
    Eigen::Vector3d plo = Eigen::Vector3d::Constant(1e300), phi = -plo;
    for (const auto& p : positions) {
        plo = plo.cwiseMin(p);
        phi = phi.cwiseMax(p);
    }
    const double weld = L.options.weldDistance * (phi - plo).norm();
    std::vector<int> vertexPatch(positions.size(), -1);
    for (long t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) vertexPatch[triangles[t][k]] = trianglePatch[t];
    const double cell = std::max(weld * 4.0, 1e-300);
    std::unordered_map<long long, std::vector<int>> grid;
    auto ckey = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
        const long long x = static_cast<long long>(std::floor(p.x() / cell)) + dx;
        const long long y = static_cast<long long>(std::floor(p.y() / cell)) + dy;
        const long long z = static_cast<long long>(std::floor(p.z() / cell)) + dz;
        return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
    };
    for (int v = 0; v < static_cast<int>(positions.size()); ++v)
        if (vertexPatch[v] >= 0) grid[ckey(positions[v], 0, 0, 0)].push_back(v);
    // A point where one patch has two vertices is singular (pole, collapsed edge).
    std::vector<char> singular(positions.size(), 0);
    auto near = [&](int v, const std::function<void(int)>& f) {
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    auto it = grid.find(ckey(positions[v], dx, dy, dz));
                    if (it == grid.end()) continue;
                    for (int w : it->second)
                        if (w != v && (positions[w] - positions[v]).norm() <= weld) f(w);
                }
    };
    for (int v = 0; v < static_cast<int>(positions.size()); ++v)
        if (vertexPatch[v] >= 0)
            near(v, [&](int w) {
                if (vertexPatch[w] == vertexPatch[v]) singular[v] = 1;
            });
    // One 3D point, one id (the lowest vertex there), so that mesh edges of two
    // patches can be matched: two patches are sewn at a point only where they also
    // share an edge through it — a face touching another at a corner only (a vertex
    // of the B-rep where several faces meet) is not a seam.
    const int nv = static_cast<int>(positions.size());
    std::vector<int> pointId(nv);
    for (int v = 0; v < nv; ++v) {
        pointId[v] = v;
        if (vertexPatch[v] >= 0)
            near(v, [&](int w) { pointId[v] = std::min(pointId[v], w); });
    }
    std::vector<std::vector<std::pair<int, int>>> edgesAt(nv);  // point -> (other point, patch)
    for (long t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const int a = pointId[triangles[t][k]], b = pointId[triangles[t][(k + 1) % 3]];
            if (a == b) continue;
            edgesAt[a].emplace_back(b, trianglePatch[t]);
            edgesAt[b].emplace_back(a, trianglePatch[t]);
        }
    for (auto& e : edgesAt) {
        std::sort(e.begin(), e.end());
        e.erase(std::unique(e.begin(), e.end()), e.end());
    }
    auto shareEdge = [&](int point, int p, int q) {
        const auto& e = edgesAt[point];
        for (const auto& [other, patch] : e)
            if (patch == p && std::binary_search(e.begin(), e.end(), std::make_pair(other, q))) return true;
        return false;
    };
    for (int v = 0; v < static_cast<int>(positions.size()); ++v) {
        if (vertexPatch[v] < 0 || singular[v]) continue;
        near(v, [&](int w) {
            if (w <= v || singular[w] || vertexPatch[w] == vertexPatch[v]) return;
            if (L.patchChart[vertexPatch[w]] != L.patchChart[vertexPatch[v]]) return;
            if (!shareEdge(pointId[v], vertexPatch[v], vertexPatch[w])) return;
            const int p = std::min(vertexPatch[v], vertexPatch[w]), q = std::max(vertexPatch[v], vertexPatch[w]);
            if (L.options.measurePair && !L.options.measurePair(p, q)) return;
            ++r.seamPairs;
            r.maxSeamGap = std::max(r.maxSeamGap, (L.uvs[w] - L.uvs[v]).norm());
        });
    }
}

}  // namespace

UvCheck checkUvLayout(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector2d>& uvs,
                      const std::vector<std::array<int, 3>>& triangles, const std::vector<int>& trianglePatch,
                      const std::vector<int>& patchChart, const std::vector<int>& patchSign,
                      const UvCheckOptions& options) {
    UvCheck r;
    r.triangles = static_cast<long>(triangles.size());
    Layout L{positions, uvs, triangles, trianglePatch, patchChart, options, {}, {}, 0.0, {}, {}};
    measureAreas(L, r);
    countOrientation(L, patchSign, r);
    countOverlaps(L, r);
    measureSeams(L, r);
    return r;
}

}  // namespace nurbs_atlas
