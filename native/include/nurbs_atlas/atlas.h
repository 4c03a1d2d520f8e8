#pragma once
/// \file atlas.h
/// The whole pipeline: flatten → fit → seams → charts → pack → measure.
#include <algorithm>
#include <vector>

#include "nurbs_atlas/charts.h"
#include "nurbs_atlas/pack.h"
#include "nurbs_atlas/tessellate.h"
#include "nurbs_atlas/uv_check.h"
#include "nurbs_atlas/texture_fit.h"

namespace nurbs_atlas {

struct AtlasOptions {
    FlattenOptions flatten;
    FitOptions fit;
    SeamOptions seams;
    ChartOptions charts;
    PackOptions pack;  ///< method, image size, margin, tiles; rotations only with strictness none
};

struct AtlasTimings {
    double flatten = 0, fit = 0, seams = 0, placement = 0, segmentation = 0, overlap = 0, adjust = 0, pack = 0,
           metrics = 0, total = 0;
};

struct AtlasPatch {
    TextureSurface texture;      ///< final texture NURBS: (u,v) → atlas coordinates in [0,1]² (or its UDIM tile)
    int chart = -1;
    int orientation = 1;         ///< sign of det J_T relative to (u,v): triangles are wound with it
    DistortionMetrics metrics;   ///< continuous, of the final texture
    double flattenEnergy = 0.0;
    int flattenIterations = 0;
    int gridFoldovers = 0;
    double fitMaxError = 0.0;
    int insertedKnots = 0;
};

struct AtlasChart {
    std::vector<int> patches;
    Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();  ///< box in the atlas
    double area = 0.0;           ///< area of its patches' outlines in the atlas
    int quarterTurns = 0;        ///< the packing's counter-clockwise quarter turns
    int tile = 0;                ///< its UDIM tile (0: 1001, the unit square; see PackOptions::tiles)
};

struct AtlasResult {
    std::vector<AtlasPatch> patches;
    std::vector<AtlasChart> charts;
    SeamGraph seams;
    std::vector<SeamState> seamStates;
    std::vector<int> sewOrder;
    ChartStats chartStats;
    DistortionMetrics overall;     ///< all patches in one normalisation
    /// The share of the surface within the threshold's tolerance (area distortion within
    /// [1/(1+t), 1+t], angle distortion within 1+t), as DistortionSummary::within; and the
    /// same at tolerances around it (kWithinLevels × t): the distortion histogram of Fig. 7,
    /// cumulative, with the threshold at its middle.
    struct Level {
        double tolerance = 0.0, area = 0.0, angle = 0.0;
    };
    static constexpr double kWithinLevels[] = {0.25, 0.5, 1.0, 2.0, 4.0};
    struct {
        double threshold = 0.0, area = 0.0, angle = 0.0;
        std::vector<Level> levels;
    } withinTolerance;
    double packingEfficiency = 0.0;///< Σ chart area / atlas area
    /// Atlas units per model unit: an atlas unit is the image's longer side, so (u,v) is the
    /// atlas point over textureExtent (both 1 for a square image).
    double atlasScale = 0.0;
    int textureWidth = 0, textureHeight = 0;  ///< pixels of one tile's image it was packed for
    int tiles = 1;                 ///< UDIM tiles it spans (PackOptions::tiles)
    /// The image's sides over its longer one: (u,v) times this is isotropic (square texels).
    Eigen::Vector2d extent() const { return textureExtent(textureWidth, textureHeight); }
    /// Texels per millimetre of the surface, the same on every chart and in both directions
    /// (the longer side's pixels × atlasScale over the model unit in mm): two atlases at one
    /// density match.
    double texelsPerMm(const Model& model) const {
        return std::max(textureWidth, textureHeight) * atlasScale / (1000.0 * model.metresPerUnit);
    }
    AtlasTimings seconds;
};

/// Runs the pipeline; per-patch stages in parallel on context.threads() workers,
/// with the same result for any thread count. Validates the model first.
AtlasResult buildAtlas(const Model& model, const AtlasOptions& options = {}, RunContext* context = nullptr);

/// The model tessellated (grid per knot span) with every vertex's UV the
/// patch's final texture NURBS at its (u,v); triangles of a patch with
/// orientation -1 are wound the other way, so every UV triangle is counter-clockwise.
struct AtlasMesh {
    Tessellation mesh;
    std::vector<Eigen::Vector2d> uvs;
};
AtlasMesh atlasMesh(const Model& model, const AtlasResult& atlas, int samplesPerSpan);

/// The same on any tessellation of `model` with (u,v) per vertex — Open CASCADE's trimmed
/// mesh of a CAD model, for one: UVs from the texture NURBS, triangles wound by orientation;
/// with `followTexture`, refined first where its triangles would not carry the texture
/// (refineForTexture: a mesher's slivers). Grids (atlasMesh) keep their structure.
AtlasMesh atlasMeshOf(Tessellation mesh, const Model& model, const AtlasResult& atlas, bool followTexture = false);

/// Textures from (u,v) into atlas units, where texels are square: each control point times
/// `extent` (AtlasResult::extent; a square image leaves them as they are).
std::vector<TextureSurface> atlasUnits(std::vector<TextureSurface> textures, const Eigen::Vector2d& extent);

/// The atlas's texture NURBS, one per patch (what refineForTexture takes).
std::vector<TextureSurface> textureSurfaces(const AtlasResult& atlas);

/// checkUvLayout on an atlas mesh, measuring seam gaps only between patch pairs
/// whose seams are all sewn.
UvCheck checkAtlasMesh(const AtlasResult& atlas, const AtlasMesh& mesh, const UvCheckOptions& options = {});

/// JSON report of an atlas: options-independent summary, charts, seams, patches, metrics, timings.
std::string atlasJson(const Model& model, const AtlasResult& atlas);

}  // namespace nurbs_atlas
