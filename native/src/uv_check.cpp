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

}  // namespace

UvCheck checkUvLayout(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector2d>& uvs,
                      const std::vector<std::array<int, 3>>& triangles, const std::vector<int>& trianglePatch,
                      const std::vector<int>& patchChart, const std::vector<int>& patchSign,
                      const UvCheckOptions& options) {
    UvCheck r;
    const long nt = static_cast<long>(triangles.size());
    r.triangles = nt;
    std::vector<double> tarea(nt), area3(nt);
    double total3 = 0.0;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    for (long t = 0; t < nt; ++t) {
        const auto& T = triangles[t];
        const double a = 0.5 * cross(uvs[T[1]] - uvs[T[0]], uvs[T[2]] - uvs[T[0]]);
        const double a3 = 0.5 * (positions[T[1]] - positions[T[0]]).cross(positions[T[2]] - positions[T[0]]).norm();
        tarea[t] = std::abs(a);
        area3[t] = a3;
        total3 += a3;
        r.uvArea += std::abs(a);
        for (int k = 0; k < 3; ++k) {
            lo = lo.cwiseMin(uvs[T[k]]);
            hi = hi.cwiseMax(uvs[T[k]]);
        }
    }
    // Orientation, on triangles with surface area (a pole's triangles have none and no orientation).
    // Slivers (cornetta: a triangle of 7e-8 of the mean area along a trim, its nodes 5e-6
    // outside the domain, UV area -1e-14) and a pole's triangles have no orientation.
    const double degenerate3 = nt > 0 ? options.sliverFraction * total3 / static_cast<double>(nt) : 0.0;
    for (long t = 0; t < nt; ++t) {
        if (!(area3[t] > degenerate3)) continue;
        const auto& T = triangles[t];
        const double a = 0.5 * cross(uvs[T[1]] - uvs[T[0]], uvs[T[2]] - uvs[T[0]]);
        // An area within what rounding its corners to single precision (Blender's UV layers)
        // can change has no orientation: zero (a triangle that collapses in UV).
        double perimeter = 0.0, magnitude = 1.0;
        for (int k = 0; k < 3; ++k) {
            perimeter += (uvs[T[(k + 1) % 3]] - uvs[T[k]]).norm();
            magnitude = std::max(magnitude, uvs[T[k]].cwiseAbs().maxCoeff());
        }
        if (std::abs(a) <= 0.5 * perimeter * magnitude * 0x1p-23) ++r.zeroArea;
        else if (a * patchSign[trianglePatch[t]] < 0.0) ++r.flipped;
    }
    // Overlaps: a uniform grid over UV space, cell ~ mean triangle size.
    if (nt > 0) {
        const double cell = std::max(std::sqrt(r.uvArea / nt) * 2.0, 1e-12 * (hi - lo).norm() + 1e-300);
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
                        const double smaller = std::min(tarea[t], tarea[u]);
                        if (!(smaller > degenerate) || !(ov > options.overlapFraction * smaller)) continue;
                        if (!(area3[t] > degenerate3) || !(area3[u] > degenerate3)) continue;  // a pole's triangle
                        if (patchChart[trianglePatch[t]] == patchChart[trianglePatch[u]]) ++r.overlapsWithinCharts;
                        else ++r.overlapsBetweenCharts;
                        const int a = std::min(trianglePatch[t], trianglePatch[u]);
                        const int b = std::max(trianglePatch[t], trianglePatch[u]);
                        r.overlappingPatches.push_back({a, b});
                    }
                }
        }
    }
    std::sort(r.overlappingPatches.begin(), r.overlappingPatches.end());
    r.overlappingPatches.erase(std::unique(r.overlappingPatches.begin(), r.overlappingPatches.end()),
                               r.overlappingPatches.end());
    // Seams: vertices of different patches of one chart at one 3D point, on an edge both share.
    {
        Eigen::Vector3d plo = Eigen::Vector3d::Constant(1e300), phi = -plo;
        for (const auto& p : positions) {
            plo = plo.cwiseMin(p);
            phi = phi.cwiseMax(p);
        }
        const double weld = options.weldDistance * (phi - plo).norm();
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
                if (patch == p &&
                    std::binary_search(e.begin(), e.end(), std::make_pair(other, q)))
                    return true;
            return false;
        };
        for (int v = 0; v < static_cast<int>(positions.size()); ++v) {
            if (vertexPatch[v] < 0 || singular[v]) continue;
            near(v, [&](int w) {
                if (w <= v || singular[w] || vertexPatch[w] == vertexPatch[v]) return;
                if (patchChart[vertexPatch[w]] != patchChart[vertexPatch[v]]) return;
                if (!shareEdge(pointId[v], vertexPatch[v], vertexPatch[w])) return;
                const int p = std::min(vertexPatch[v], vertexPatch[w]), q = std::max(vertexPatch[v], vertexPatch[w]);
                if (options.measurePair && !options.measurePair(p, q)) return;
                ++r.seamPairs;
                r.maxSeamGap = std::max(r.maxSeamGap, (uvs[w] - uvs[v]).norm());
            });
        }
    }
    return r;
}

}  // namespace nurbs_atlas
