#pragma once
/// \file cad.h
/// Trimmed NURBS from CAD files through Open CASCADE — the only code that includes
/// it. STEP (.step/.stp), IGES (.iges/.igs) and BRep (.brep): every face becomes a
/// patch with its exact NURBS (analytic and Bezier faces converted, periodic ones
/// made non-periodic), its trim loops from the pcurves (outer loop and holes),
/// the face's orientation, its name, and the file's unit. Faces that cannot be
/// converted are listed with the reason, never dropped silently.
#include <memory>
#include <string>
#include <vector>

#include "nurbs_atlas/model.h"
#include "nurbs_atlas/tessellate.h"

namespace nurbs_atlas {

struct CadSkipped {
    int face = -1;        ///< 1-based face index in the file's shape
    std::string reason;
};

struct CadImport {
    Model model;                      ///< a patch per usable face or piece of one; Patch::sourceId = face index
    std::vector<CadSkipped> skipped;  ///< faces left out and why
    int faces = 0;                    ///< faces in the file (Open CASCADE's count)
    int trimmedFaces = 0;             ///< faces read with trims other than their domain (in a piece, for a split face)
    std::string format;               ///< "STEP", "IGES" or "BRep"
    int repairedPcurves = 0;          ///< edges whose pcurve the NURBS conversion broke, rebuilt
    /// Closed faces (full spheres, tori, cylinders, cones) cut into pieces of at most a
    /// quarter turn (turnSplits), in the shape itself; the pieces keep their face's
    /// sourceId and (u,v), and Patch::shapeFace says which piece of the shape each is.
    int splitFaces = 0;
    std::vector<std::string> splitNotes;  ///< closed faces kept whole, and why
    std::shared_ptr<void> shape;      ///< the Open CASCADE shape (for meshing); opaque here
};

/// Reads a CAD file. Throws InvalidInput naming the file when it cannot be read or
/// holds no face (the reason from Open CASCADE when it gives one).
CadImport readCad(const std::string& path);

/// Whether the path has one of the extensions readCad understands.
bool isCadFile(const std::string& path);

/// Builds the embedded CAD test part with Open CASCADE — a 60 × 40 × 20 mm block
/// with its vertical edges filleted (r 6) and a through hole (r 8) — and writes it
/// by the path's extension as .brep, .step/.stp or .iges/.igs, so tests and the
/// README need no downloaded file.
void writeCadDemoPart(const std::string& path);

/// The second embedded part: a turned knob — a profile with cones and a fillet
/// revolved a full turn about z (periodic surfaces, seam edges), with a slot milled
/// across its top and two cross holes drilled through it (trimmed cones, planes
/// whose outlines span their domain without being it) — written as writeCadDemoPart does.
void writeCadRevolvedPart(const std::string& path);

/// Open CASCADE's mesher on the imported shape (watertight across shared edges)
/// at a deflection relative to the model's size; every vertex keeps the (u,v) of
/// its face, so any texture NURBS can be evaluated there. Triangles are counter-
/// clockwise along S_u × S_v of their patch (as tessellateGrid's).
Tessellation tessellateCad(const CadImport& cad, double relativeDeflection = 1e-3);

/// The imported faces (after conversion to NURBS, skipped ones included, in face
/// order, a cut closed face as its pieces) as BRep text, so that a host can keep the
/// shape — e.g. in a .blend — and mesh it again later without the file.
std::string cadShapeBrep(const CadImport& cad);

/// tessellateCad() on a shape kept as cadShapeBrep() text: a patch of `model` is face
/// shapeFace of the text (face sourceId when it has no shapeFace), and positions are `model`'s patches at each node's
/// (u,v) (so a model scaled to the host's units gives positions in those units).
/// Throws InvalidInput when the text is not such a shape.
Tessellation tessellateBrep(const std::string& brep, const Model& model, double relativeDeflection = 1e-3);

/// The third embedded model, for closed faces: a full sphere (two poles), a full
/// torus (closed both ways), a cone with its apex, a cylinder cut by a plane tilted
/// 30 degrees, and a box 0.1 µm thick (its four sides collapse to curves) — solids
/// side by side, written as writeCadDemoPart does.
void writeCadClosedFaces(const std::string& path);

namespace detail {
/// How readCad mends a face's trim loops read from its pcurves (exposed for tests):
/// curves moved by whole periods of a closed direction to chain, small gaps closed,
/// a gap along an edge the surface collapses (a pole) joined by a line along it,
/// slight overshoots of the domain [u0,u1]×[v0,v1] pulled in.
void tidyTrims(Patch& patch, bool closedU, bool closedV, double u0, double u1, double v0, double v1,
               double faceTolerance);

/// The embedded knob (writeCadRevolvedPart) converted to NURBS, with every seam's
/// second pcurve broken as Open CASCADE 7.6's conversion breaks some in real files (a
/// line across the domain instead of along the seam): for the test of repairPcurves.
void writeCadPartWithBrokenSeams(const std::string& path);

/// One full torus face (R 12, r 4) whose parameters run from 2π·periodsU and 2π·periodsV
/// — its pcurves whole periods away from where a reader would put them — written by the
/// path's extension.
void writeCadTorus(const std::string& path, int periodsU, int periodsV);

/// One face of a sphere (radius 10) between two meridians `degrees` apart, from pole to
/// pole, written by the path's extension.
void writeCadSphereLune(const std::string& path, double degrees);
}  // namespace detail

}  // namespace nurbs_atlas
