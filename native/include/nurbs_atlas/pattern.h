#pragma once
/// \file pattern.h
/// A sewing pattern of an atlas: every chart as a flat piece at true physical size
/// (model units × metresPerUnit → mm). Each piece is the union of its patches in the
/// atlas: its sewing line (outer loops counter-clockwise, holes clockwise) and, with a
/// seam allowance, its cut line offset outwards. Patch borders inside a piece are sewn
/// lines, and on both sides of every cut seam sit the same label and the same notches,
/// so that the pieces can be sewn back together; a grain line per piece follows the main
/// texture direction. The pieces stay where the atlas put them, or are nested on a roll
/// of material of a given width, turned only as far as the strictness allows.
///
/// Coordinates are millimetres with y up (the roll's length runs along +y); the SVG
/// writer flips y for its own convention.
#include <string>
#include <vector>

#include "nurbs_atlas/atlas.h"

namespace nurbs_atlas {

struct PatternOptions {
    std::string title = "NURBS Atlas sewing pattern";
    double notchLength = 4.0;     ///< mm
    double marginMm = 10.0;       ///< around the drawing
    /// Turns allowed on the roll, from the grain: strong keeps the grain along the roll
    /// (turned 180° at most), weak within the pieces' α bound (charts.h) of it, none any.
    Strictness strictness = Strictness::None;
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< main texture direction: the grain
    double rollWidthMm = 0.0;     ///< > 0: nest the pieces on a roll this wide; 0: the atlas layout
    double gapMm = 5.0;           ///< between nested pieces
    double seamAllowanceMm = 0.0; ///< the cut line this far outside the sewing line (mitred corners)
};

struct PatternPiece {
    int chart = -1;
    std::string name;                                    ///< "chart 3": the atlas' chart number
    std::vector<int> patches;
    std::vector<std::vector<Eigen::Vector2d>> sewLine;   ///< the piece's outline, mm
    std::vector<std::vector<Eigen::Vector2d>> cutLine;   ///< sewLine offset by the allowance (the same without)
    double area = 0.0;          ///< inside the sewing line, mm²
    double cutArea = 0.0;       ///< inside the cut line, mm² (the material it takes)
    double patchArea = 0.0;     ///< Σ its patches' outlines in the atlas, mm² (area without the union's closing)
    Eigen::Vector2d grainFrom = Eigen::Vector2d::Zero(), grainTo = Eigen::Vector2d::Zero();
    Eigen::Vector2d labelAt = Eigen::Vector2d::Zero();   ///< where its name goes: deep inside the piece
    double labelRoom = 0.0;     ///< distance from labelAt to the sewing line, mm
    double rotation = 0.0;      ///< radians turned (counter-clockwise) from the atlas for the roll
    double grainTurn = 0.0;     ///< radians between the grain and the roll's length (+y), after nesting
    double alpha = 1e300;       ///< allowed |turn| of the grain from the roll's length (strictness)
};

struct PatternPolyline {
    int piece = -1;
    std::vector<Eigen::Vector2d> points;
};

struct PatternLabel {
    int piece = -1;
    std::string text;
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
};

struct PatternNotch {
    int piece = -1;
    Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
};

struct Pattern {
    std::vector<PatternPiece> pieces;            ///< one per chart, in chart order
    std::vector<PatternPolyline> sewnBorders;    ///< patch borders inside a piece
    std::vector<PatternLabel> seamLabels;        ///< two per cut seam: one on each side
    std::vector<PatternNotch> notches;           ///< three per cut seam and side
    int cutSeams = 0;                            ///< labelled cut seams
    bool nested = false;                         ///< on a roll (else in the atlas' layout)
    double width = 0.0;   ///< mm: the roll's width, or the atlas' side
    double length = 0.0;  ///< mm: the roll's length used, or the atlas' side
    double yield = 0.0;   ///< Σ cut area / (width × length)
    double seamAllowanceMm = 0.0;
};

/// The pattern from the parts of an atlas (so that a stored atlas can be drawn again):
/// the model, its seam graph, each seam's state, the final texture NURBS in atlas units
/// (atlasUnits: square texels), each patch's chart and the atlas scale (atlas units per
/// model unit). Throws InvalidInput when a
/// piece is wider than the roll at every turn the strictness allows, naming the piece.
Pattern buildPattern(const Model& model, const SeamGraph& seams, const std::vector<SeamState>& states,
                     const std::vector<TextureSurface>& textures, const std::vector<int>& patchChart,
                     double atlasScale, const PatternOptions& options = {}, const RunContext* context = nullptr);

Pattern buildPattern(const Model& model, const AtlasResult& atlas, const PatternOptions& options = {},
                     const RunContext* context = nullptr);

/// SVG at true size (mm) (the options' title and margin): cut lines solid, sewing lines inside an allowance and sewn
/// borders dashed, seam labels and notches in red, grain lines with arrows, piece names,
/// a legend with the roll's size and yield, a 100 mm scale bar.
std::string patternSvg(const Pattern& pattern, const PatternOptions& options = {});

/// DXF (AutoCAD 2000, millimetres) through dxflib: closed polylines on layer CUT (the cut
/// line; holes as their own loops), SEW (the sewing line, when there is an allowance),
/// SEWN (patch borders inside a piece), NOTCHES, LABELS (seam labels), GRAIN (a line with
/// arrows) and NAMES (piece names). Throws std::runtime_error when the file cannot be written.
void writePatternDxf(const Pattern& pattern, const std::string& path);

/// The pattern as an RGB PNG `pixels` across (its height in proportion): pieces filled in
/// their chart's colour, cut lines dark, sewing lines inside an allowance a darker colour,
/// grain lines blue, the roll's edges.
std::string patternPng(const Pattern& pattern, int pixels = 1024);

/// JSON report: per piece its name, chart, patches, areas, turn; the layout's size and yield.
std::string patternJson(const Pattern& pattern);

/// sewingPatternSvg(...) = patternSvg(buildPattern(...)).
std::string sewingPatternSvg(const Model& model, const AtlasResult& atlas, const PatternOptions& options = {});

/// The atlas layout as SVG, 1024 px along each tile's longer side (the image's aspect):
/// each patch's outline filled in its chart's colour, every UDIM tile outlined.
std::string layoutSvg(const AtlasResult& atlas);

/// The atlas layout as an RGB PNG of the image's aspect, `size` pixels along its longer
/// side: each chart in its colour, patch borders darker; of a tiled atlas, UDIM tile `tile`
/// (0: 1001, the unit square).
std::string layoutPng(const AtlasResult& atlas, int size = 1024, int tile = 0);

/// The same from the parts of a stored atlas: each patch's boundary, final texture and chart,
/// and the image's sides over its longer one (AtlasResult::extent).
std::string layoutPng(const std::vector<PatchBoundary>& boundaries, const std::vector<TextureSurface>& textures,
                      const std::vector<int>& patchChart, int size = 1024, int tile = 0,
                      const Eigen::Vector2d& extent = Eigen::Vector2d::Ones());

}  // namespace nurbs_atlas
