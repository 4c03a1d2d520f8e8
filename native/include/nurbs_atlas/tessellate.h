#pragma once
/// \file tessellate.h
/// Triangle meshes of a model with the (u,v) of every vertex, so that any
/// per-patch function of (u,v) — above all a texture NURBS — can be evaluated
/// at the vertices exactly.

#include <array>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

struct Tessellation {
    std::vector<Eigen::Vector3d> positions;
    std::vector<Eigen::Vector2d> parameters;     ///< (u,v) of each vertex in its patch
    std::vector<int> vertexPatch;                ///< patch of each vertex
    std::vector<std::array<int, 3>> triangles;   ///< counter-clockwise seen along +S_u × S_v
    std::vector<int> trianglePatch;
};

/// A grid per patch with `samplesPerSpan` segments in every knot span, so that
/// doubling it nests the grid. Trimmed patches keep the triangles whose centroid
/// is inside the trim, with their outside vertices snapped onto the trim (a
/// snapped grid, not a conforming trim triangulation: the CAD path uses Open
/// CASCADE's mesher).
Tessellation tessellateGrid(const Model& model, int samplesPerSpan);

/// A grid of `segments` × `segments` equal steps over each patch's whole domain,
/// whatever its knots (a subdivision surface at level L: 2^L per base face), with
/// trims handled as tessellateGrid's. Doubling `segments` nests the grid.
Tessellation tessellateUniform(const Model& model, int segments);

/// The same with a count per patch (a subdivision surface's corner patches of an
/// n-gon take half as many as its quads, so their grids meet without T-junctions).
Tessellation tessellateUniform(const Model& model, const std::vector<int>& segments);

/// The grid parameters of one direction: every distinct knot in the domain and
/// `samplesPerSpan - 1` equally spaced values inside each span.
std::vector<double> gridParameters(const std::vector<double>& knots, int order, int count, int samplesPerSpan);

/// Wavefront OBJ text: `v`, `vt` (the given per-vertex 2D coordinates, or the
/// (u,v) when `uvs` is null), one `g` group per patch, faces.
std::string toObj(const Tessellation& t, const Model& model, const std::vector<Eigen::Vector2d>* uvs = nullptr);

}  // namespace nurbs_atlas
