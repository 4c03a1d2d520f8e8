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

/// Removes the triangles with two corners at one 3D point (within 1e-9 of the mesh's
/// extent, the distance at which the add-on welds vertices): a pole's fan, an edge that
/// collapses in 3D. They carry no surface and their UVs no texel a painter reaches.
/// Vertices stay (unused ones too), so indices into them keep their meaning.
void dropCollapsed(Tessellation& mesh);

struct TextureRefineOptions {
    /// A triangle is refined when one of its singular values (of its own affine map from
    /// the triangle to its UVs) differs from the texture's at its centroid by more than
    /// this fraction.
    double tolerance = 0.05;
    int rounds = 8;    ///< passes; each changes a triangle at most once
    int threads = 0;   ///< per-patch work; 0 = all cores (the result does not depend on it)
    std::vector<int> patches;  ///< the patches to refine (their borders with others too); empty = all
};

/// Makes the triangles carry the texture's quality: where a triangle's own map into the
/// texture differs from the texture NURBS' continuous map at its centroid (the slivers a
/// mesher leaves along a curved border, three border nodes whose triangle bends out of
/// the surface while its UVs lie flat), one of its edges is flipped or split at its (u,v)
/// midpoint, the new vertex on the patch — whichever leaves the triangles it makes agree
/// best, if better than before. A border edge welded to other sides (faces on one CAD
/// edge, a closed face's seam) is split on its trim curves, every side at one point; one
/// without is split only where no other border comes near (a free edge): meshes stay
/// watertight. `textures[p]` is patch p's texture NURBS. New vertices are appended;
/// returns how many. Patches in parallel, the same result on any thread count.
int refineForTexture(Tessellation& mesh, const Model& model, const std::vector<TextureSurface>& textures,
                     const TextureRefineOptions& options = {});

/// Wavefront OBJ text: `v`, `vt` (the given per-vertex 2D coordinates, or the
/// (u,v) when `uvs` is null), one `g` group per patch, faces.
std::string toObj(const Tessellation& t, const Model& model, const std::vector<Eigen::Vector2d>* uvs = nullptr);

}  // namespace nurbs_atlas
