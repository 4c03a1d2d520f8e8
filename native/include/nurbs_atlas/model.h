#pragma once
/// \file model.h
/// A model is a list of trimmed NURBS patches. A patch is a surface plus its
/// trim loops (closed chains of 2D NURBS curves in the surface's parameter
/// domain: one outer loop, any number of inner loops = holes) plus a name and
/// the id of what it came from (Blender object/spline, B-rep face).

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "nurbs_atlas/nurbs.h"

namespace nurbs_atlas {

/// A closed chain of trimming curves; each curve ends where the next begins.
struct TrimLoop {
    std::vector<NurbsCurve2> curves;
    bool outer = true;  ///< false for a hole
};

struct Patch {
    NurbsSurface surface;
    std::vector<TrimLoop> trims;  ///< empty: the whole rectangular domain is kept
    std::string name;
    int sourceId = -1;            ///< e.g. Blender spline index or B-rep face index; -1 unknown
    /// The face of the host's B-rep shape this patch was read from, 1-based, where it
    /// is not face sourceId: a piece of a closed CAD face split in the shape (all
    /// pieces keep the face's sourceId). -1: face sourceId.
    int shapeFace = -1;
    bool reversed = false;        ///< the kept side's normal is -(S_u × S_v) (a reversed B-rep face)
    bool freeEdges = false;       ///< with the model's topology: an edge of this patch is shared by no other
    bool hasColour = false;       ///< the file gave this face a colour
    Eigen::Vector3f colour{0.8f, 0.8f, 0.8f};  ///< linear RGB in [0, 1] when hasColour

    bool isTrimmed() const { return !trims.empty(); }
};

struct Model {
    std::vector<Patch> patches;
    double metresPerUnit = 1.0;  ///< length of one model unit in metres (Blender's unit scale)
    /// Topology, when the source has it (a B-rep's shared edges, a mesh's adjacency):
    /// the pairs (a <= b) of patches that share an edge; (a, a) for a patch whose
    /// boundary meets itself (the seam edge of a closed face). With topologyKnown the
    /// seam step sews these pairs, and by distance only between patches that both have
    /// free edges (an unsewn B-rep, loose faces); without it, every pair within the sewing tolerance.
    bool topologyKnown = false;
    std::vector<std::pair<int, int>> adjacency;
    /// Per adjacency pair: how far apart the two patches' boundaries may be along
    /// their shared edges (a B-rep edge's tolerance), in model units; 0 when not given.
    std::vector<double> adjacencyTolerance;

    /// Whether patches a and b may be sewn: they share an edge, both have free edges,
    /// or the topology is unknown.
    bool adjacent(int a, int b) const;
    /// Adds the pair (min, max) once (adjacency kept sorted, the larger tolerance
    /// kept) and marks the topology known.
    void addAdjacency(int a, int b, double tolerance = 0.0);
    /// The tolerance of the pair (a, b) by the topology; 0 when none is given.
    double adjacencyToleranceOf(int a, int b) const;
};

/// Tolerances of validate(), relative to the patch's size.
struct ValidateOptions {
    double zeroAreaRelative = 1e-12;  ///< area / (control-point bbox diagonal)^2 below this is "zero area"
    double collinearRelative = 1e-6;  ///< all control points this close (× diagonal) to one line: collapsed
    double trimGapRelative = 1e-6;    ///< gap between consecutive trim curves / domain diagonal
    double trimOutsideRelative = 1e-6;///< how far a trim may leave the domain / domain diagonal
    double trimTwistRelative = 1e-3;  ///< crossings of trim edges within this of the domain diagonal are tolerance
};

/// Every problem in the model, each naming the patch (index and name), the
/// field, what was expected and what was found: knot counts, decreasing knots,
/// orders out of range, NaN/Inf, weights <= 0, zero-area patches, trim loops
/// that are not closed or leave the domain. Empty when the model is usable.
std::vector<Problem> validate(const Model& model, const ValidateOptions& options = {});

/// The problems of one patch (validate() for a one-patch model, indexed `index`).
std::vector<Problem> validatePatch(const Patch& patch, int index, const ValidateOptions& options = {});

/// Throws InvalidInput listing every problem of validate().
void validateOrThrow(const Model& model, const ValidateOptions& options = {});

/// Diagonal of the bounding box of a surface's control points (its size; the
/// surface lies inside that box).
double controlDiagonal(const NurbsSurface& s);

/// Approximate area of the untrimmed surface by Gauss–Legendre quadrature per knot span.
double surfaceArea(const NurbsSurface& s, int pointsPerSpan = 4);

/// The trim loops as closed polygons in (u,v): each curve sampled with at least
/// `samplesPerSpan` segments per knot span (one for linear pieces), each split
/// further until it lies within 2e-4 of the domain's diagonal of the curve.
/// No repeated closing point.
std::vector<std::vector<Eigen::Vector2d>> trimPolygons(const Patch& patch, int samplesPerSpan = 8);

/// The part of the domain the trim keeps: the domain clipped to the bounding box of
/// the outer loops of `polygons` (trimPolygons(patch)), as {u range, v range}. The
/// whole domain for an untrimmed patch or a box without area.
std::array<std::array<double, 2>, 2> keptDomain(const Patch& patch,
                                                 const std::vector<std::vector<Eigen::Vector2d>>& polygons);

/// The two pieces of a surface cut at parameter t of one direction (t strictly
/// inside the domain): knot t inserted to full multiplicity (exact, Boehm), the
/// control net split there. Each piece evaluates exactly as the surface on its side,
/// at the same (u,v).
std::pair<NurbsSurface, NurbsSurface> splitSurface(const NurbsSurface& s, bool alongU, double t);

/// A surface as a point function of (u,v), for the rules below: a NurbsSurface, or
/// Open CASCADE's surface of a face (which also evaluates past one period).
using PointFunction = std::function<Eigen::Vector3d(double, double)>;

/// A parameter rectangle [u0,u1] x [v0,v1].
struct ParameterBox {
    double u0, u1, v0, v1;
};

/// Whether the surface closes on itself in one direction over `box` (S(start, w) =
/// S(end, w) for every w, to `tolerance`, a length): a cylinder around u, a torus
/// both ways. A direction whose ends are one point (a cone's apex) does not close.
bool closedOver(const PointFunction& s, bool alongU, const ParameterBox& box, double tolerance);

/// closedOver() for a NurbsSurface on its domain, `tolerance` × its size.
bool closedDirection(const NurbsSurface& s, bool alongU, double tolerance = 1e-9);

/// Where to cut one direction of a closed surface, the rule for Blender's closed
/// splines and closed CAD faces alike: each piece turns at most 1/`piecesPerTurn`
/// of a full turn. The turn of a piece is how far the tangent of its isocurves
/// turns along the direction (the most over isocurves across the other direction):
/// a full circle turns 2π, a sphere's meridian π, a straight line 0. The cuts fall
/// where the turn is shared equally among the pieces (quarter turns of a circle at
/// any parametrisation), moved onto one of `knots` within 1/512 of the range.
/// Returns the parameters inside the box's range, increasing; empty when one piece
/// suffices.
std::vector<double> turnSplits(const PointFunction& s, bool alongU, const ParameterBox& box, int piecesPerTurn,
                               const std::vector<double>& knots = {});

/// The model with every untrimmed patch that closes on itself cut exactly (knot
/// insertion) by turnSplits() in both directions: a closed patch flattened whole
/// must tear or fold somewhere (Blender's one-spline torus: L2 14); as pieces, each
/// flattens well and the charts sew back what can be sewn. A piece keeps its
/// patch's parameters: (u,v) on a piece are (u,v) on the original. `origin[i]`
/// receives the original index of piece i. Trimmed patches are kept.
Model splitClosedPatches(const Model& model, int piecesPerTurn, std::vector<int>* origin = nullptr);

/// Whether (u,v) lies in the kept region: inside the domain, and — for a
/// trimmed patch — inside the polygons by the even-odd rule.
bool insideTrim(const std::vector<std::vector<Eigen::Vector2d>>& polygons, const Eigen::Vector2d& uv);
/// insideTrim at every (us[i], vs[j]) of a grid, at j · us.size() + i, the same answers: the
/// polygon edges crossing a row are found once, so a row of m points costs
/// O(edges + m log crossings) instead of O(m · edges). Empty polygons: all inside.
std::vector<char> insideTrimGrid(const std::vector<std::vector<Eigen::Vector2d>>& polygons,
                                 const std::vector<double>& us, const std::vector<double>& vs);

}  // namespace nurbs_atlas
