#pragma once
/// \file uv_check.h
/// An independent check of any UV layout on a triangle mesh — ours or
/// Blender's — that knows nothing of how the layout was made: overlapping
/// triangles (within and between charts), flipped triangles, and how far apart
/// the UVs of two patches are where their tessellations meet in 3D.
#include <array>
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace nurbs_atlas {

struct UvCheck {
    long triangles = 0;
    long overlapsWithinCharts = 0;   ///< triangle pairs of one chart whose UV interiors overlap
    long overlapsBetweenCharts = 0;  ///< pairs of different charts
    long flipped = 0;                ///< UV orientation against the expected sign (triangles with surface area)
    long zeroArea = 0;               ///< UV area zero (within single-precision rounding) while the surface area is not
    /// Vertex pairs of different patches in one chart at one 3D point on a mesh edge
    /// both patches have (they meet along an edge there, not only at a corner),
    /// leaving out points where one patch has several vertices (a pole or collapsed edge).
    long seamPairs = 0;
    double maxSeamGap = 0.0;         ///< largest UV distance of those pairs
    double uvArea = 0.0;             ///< Σ UV triangle area
    std::vector<std::array<int, 2>> overlappingPatches;  ///< distinct patch pairs (p <= q) with an overlap, ascending
};

struct UvCheckOptions {
    double overlapFraction = 0.05;   ///< intersection / smaller triangle's area that counts as overlap
    double weldDistance = 1e-7;      ///< 3D distance, × mesh bounding-box diagonal, for "one 3D point"
    /// Triangles whose 3D area is below this × the mean are mesher slivers (or a pole's
    /// triangles): they have no orientation and cover nothing, so they are not counted
    /// as flipped or overlapping (the benchmark leaves the same ones out of every layout).
    double sliverFraction = 1e-6;
    /// Which patch pairs (p < q) to measure seam gaps on; empty = every pair in one chart.
    std::function<bool(int, int)> measurePair;
};

/// `trianglePatch` gives each triangle's patch, `patchChart` each patch's chart,
/// `patchSign` the expected sign of each patch's UV orientation (+1 counter-clockwise).
/// Triangles sharing a mesh vertex are neighbours and never counted as overlapping.
UvCheck checkUvLayout(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector2d>& uvs,
                      const std::vector<std::array<int, 3>>& triangles, const std::vector<int>& trianglePatch,
                      const std::vector<int>& patchChart, const std::vector<int>& patchSign,
                      const UvCheckOptions& options = {});

}  // namespace nurbs_atlas
