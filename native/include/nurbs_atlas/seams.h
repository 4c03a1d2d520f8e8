#pragma once
/// \file seams.h
/// The seam graph (paper §5.0): every patch's boundary as 3D polylines — its
/// trim loops, or the four edges of an untrimmed domain — and the springs that
/// sew boundary points of different patches which coincide in 3D.
///
/// Sewing is by projection, not by vertex matching: each boundary vertex of a
/// patch is projected (Gauss–Newton on the exact boundary curve) onto the
/// boundary of every other patch that passes within the tolerance, so the two
/// ends of a spring are the same 3D point even when the patches are sampled
/// differently. Both directions are sewn, so each side's samples count.
/// Consecutive sewn vertices towards one partner form a run; runs of the two
/// sides that share boundary form one seam. Several patches on one edge
/// (non-manifold) give several seams. A patch touching itself (the two ends of
/// a closed cylinder) gives a self seam, which is always cut. Edges collapsed
/// to a point (poles) are never sewn.
#include <vector>

#include "nurbs_atlas/model.h"
#include "nurbs_atlas/run_context.h"

namespace nurbs_atlas {

struct SeamOptions {
    double sewTolerance = 1e-4;    ///< 3D distance for sewing, × the larger patch's bounding-box diagonal
    double chordTolerance = 5e-4;  ///< boundary polyline deviation from the curve, × the patch's diagonal
    int samplesPerSpan = 8;        ///< initial segments per knot span of a boundary curve
    int maxRefinement = 5;         ///< bisections of a segment that misses the chordal tolerance
};

struct BoundaryVertex {
    Eigen::Vector2d uv;          ///< on the patch's domain
    Eigen::Vector3d point;       ///< S(uv)
    Eigen::Vector3d normal;      ///< unit S_u × S_v (taken just inside where the surface is singular)
    Eigen::Vector3d tangent = Eigen::Vector3d::Zero();  ///< unit 3D direction of the loop at this vertex
    double length = 0.0;         ///< quadrature weight: half the 3D length of the two adjacent edges
    int curve = 0;               ///< index into PatchBoundary::curves
    double t = 0.0;              ///< parameter on that curve
    bool degenerate = false;     ///< on a curve collapsed to a point in 3D (never sewn)
};

/// The polyline edge from vertex k to vertex k+1 of a loop: a piece of one curve.
struct BoundarySegment {
    int curve = 0;
    double t0 = 0.0, t1 = 0.0;  ///< curve parameters at vertex k and at vertex k+1
};

struct BoundaryLoop {
    /// Closed (no repeated end vertex); the kept region lies to the left in (u,v):
    /// counter-clockwise for the outer loop, clockwise for holes.
    std::vector<BoundaryVertex> vertices;
    std::vector<BoundarySegment> segments;  ///< segments[k] runs from vertex k to vertex k+1 (mod n)
    bool outer = true;
};

struct PatchBoundary {
    std::vector<NurbsCurve2> curves;   ///< the boundary curves in (u,v) (domain edges as lines)
    std::vector<BoundaryLoop> loops;
};

/// One sewn pair of points, A on patch `a`, B on patch `b`; a == b only on a
/// self seam (the two sides of a closed patch), which is never sewn.
struct Spring {
    int a = -1, b = -1;
    int loopA = 0, vertexA = 0;    ///< A is this boundary vertex of patch a
    int loopB = 0, segmentB = 0;   ///< B lies on this segment (vertex k to k+1) of patch b's loop
    Eigen::Vector2d uvA, uvB;
    double length = 0.0;           ///< quadrature length of A along the seam (half its sewn neighbouring edges)
    double weight = 0.0;           ///< 10^(n_a·n_b) × length (docs/method.md, §5.2)
    double normalDot = 1.0;        ///< n_a·n_b with both normals on the same side (1 smooth, 0 a right angle)
    int seam = -1;
};

struct Seam {
    int a = -1, b = -1;            ///< a < b, or a == b for a self seam
    std::vector<int> springs;      ///< indices into SeamGraph::springs
    double length = 0.0;           ///< 3D length (half the sum of both sides' quadrature lengths)
    double weight = 0.0;           ///< Σ spring weights
    double normalDot = 1.0;        ///< length-weighted mean n_a·n_b: 1 smooth, < 1 a feature
    /// +1 when the patches' S_u × S_v sides agree across the seam (their loops run
    /// the shared boundary in opposite directions), -1 when one of them is flipped.
    int relativeOrientation = 1;
    bool self = false;
};

struct SeamGraph {
    std::vector<PatchBoundary> boundaries;  ///< per patch
    std::vector<Spring> springs;
    std::vector<Seam> seams;
    double tolerance = 0.0;                 ///< largest absolute sewing distance used
    std::vector<double> patchSize;          ///< per patch: control-point bounding-box diagonal
    std::vector<double> chordTolerances;    ///< per patch: absolute chordal tolerance of its boundary polylines
    double modelSize = 0.0;                 ///< model bounding-box diagonal
};

/// Boundary polylines of every patch and the springs between them; boundaries
/// are built in parallel. Precondition: the model validates.
SeamGraph buildSeams(const Model& model, const SeamOptions& options = {}, RunContext* context = nullptr);

/// The boundary of one patch sampled to an absolute chordal tolerance.
PatchBoundary patchBoundary(const Patch& patch, double chordTolerance, double degenerateLength,
                            const SeamOptions& options = {});

/// Bounding-box diagonal of all control points (the model's size).
double modelDiagonal(const Model& model);

}  // namespace nurbs_atlas
