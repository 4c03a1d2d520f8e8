#pragma once
/// \file subd.h
/// Subdivision surfaces as NURBS through OpenSubdiv — the only code that includes it.
/// The limit surface of Catmull–Clark subdivision is bicubic B-spline away from
/// extraordinary vertices; OpenSubdiv's Far layer gives it as a table of B-spline
/// patches (end caps at irregular vertices as B-spline patches too). Each ptex face —
/// a quad of the base mesh, or the quad at each corner of a triangle or n-gon — becomes
/// one bicubic NURBS patch with uniform knots: one span where the face is regular (the
/// limit surface exactly), 2^d spans where OpenSubdiv refined it d times around an
/// irregular vertex (exact on every regular sub-patch, a least-squares fit of the end
/// caps), so every patch is a NURBS patch and the paper's method applies unchanged.
#include <array>
#include <string>
#include <vector>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

/// A polygon mesh: faces of any size >= 3 (quads, triangles, n-gons), counter-clockwise.
struct SubdMesh {
    std::vector<Eigen::Vector3d> vertices;
    std::vector<int> faceSizes;
    std::vector<int> faceVertices;  ///< Σ faceSizes indices, face after face
    /// Semi-sharp creases: edges (two vertex indices of one face edge) and their
    /// OpenSubdiv sharpness (0 smooth, >= 10 infinitely sharp).
    std::vector<std::array<int, 2>> creaseEdges;
    std::vector<double> creaseSharpness;
    std::vector<int> cornerVertices;  ///< sharp corner vertices and their sharpness
    std::vector<double> cornerSharpness;
};

struct SubdOptions {
    /// OpenSubdiv's adaptive isolation of irregular features: a ptex face next to an
    /// extraordinary vertex gets 2^level spans per direction.
    int isolationLevel = 2;
    /// Boundary vertices: false = smooth boundary curves (Blender's "All"), true = also
    /// keep corners of valence 2 sharp (Blender's "Keep Corners").
    bool sharpBoundaryCorners = false;
};

struct SubdModel {
    Model model;               ///< one patch per ptex face, untrimmed; Patch::sourceId = base face
    std::vector<int> baseFace; ///< per patch: the base face it lies on
    std::vector<int> corner;   ///< per patch: the corner of a non-quad base face, -1 for a quad
    double maxFitError = 0.0;  ///< largest distance from OpenSubdiv's limit at the fit samples, × bbox diagonal
    int irregularFaces = 0;    ///< ptex faces that needed more than one span
};

/// Segments per patch of the mesh at subdivision level `level` (for tessellateUniform):
/// 2^level on a quad's patch, 2^(level-1) on each corner patch of another polygon (as
/// Blender subdivides it: the first level splits an n-gon into n quads), at least 1.
std::vector<int> subdivisionSegments(const SubdModel& model, int level);

/// Validates the mesh (naming the face or vertex, the field, what was expected and
/// what was found: sizes, indices, NaN/Inf, degenerate faces) and builds the limit
/// surface. Throws InvalidInput. Topology is known: patches on one base edge are
/// adjacent, as are the corner patches of one n-gon; faces on open edges have free edges.
SubdModel subdivisionModel(const SubdMesh& mesh, const SubdOptions& options = {});

/// The mesh as it is, no subdivision: a bilinear patch per quad, and per corner of any
/// other polygon the quad of its corner, the neighbouring edge middles and its centre (as
/// subdivision's first level splits it). Same validation, layout and topology as
/// subdivisionModel, so the atlas of a plain mesh is made of its own faces.
SubdModel facetedModel(const SubdMesh& mesh);

/// OpenSubdiv's own limit positions at (u,v) of ptex faces (the reference the
/// NURBS patches are fitted to): face f, (u,v) in [0,1]², one point per query.
std::vector<Eigen::Vector3d> subdivisionLimit(const SubdMesh& mesh, const std::vector<int>& ptexFace,
                                              const std::vector<Eigen::Vector2d>& uv,
                                              const SubdOptions& options = {});

/// Reads a Wavefront OBJ polygon mesh (v and f lines; v/vt/vn and negative
/// indices allowed; other lines ignored). Throws InvalidInput naming the line.
SubdMesh readObjMesh(const std::string& path);

/// A cube of 8 vertices and 6 quads (side 2, centred at the origin), for tests and the CLI.
SubdMesh subdCube();

}  // namespace nurbs_atlas
