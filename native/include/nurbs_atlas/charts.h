#pragma once
/// \file charts.h
/// Sewing flattened patches into charts (paper §5, as read in docs/method.md).
///
/// Every patch stays whole. The whole model is first relaxed rigidly (rotation +
/// translation, plus a mirror where its orientation disagrees with its neighbours'),
/// springs between sewn boundary points pulling the patches together; charts then
/// grow from single patches, each relaxed as one where it grows:
///  1. orientation: made consistent across the seam graph (a breadth-first walk
///     over seams in order of weight; a seam that contradicts the walk is cut);
///  2. alignment to the main texture direction and its rotation bound α (§5.2);
///  3. start: rotations propagated along the maximum spanning tree of the seams,
///     clamped to α, then translations by one sparse linear solve (§5.1);
///  4. relaxation of one patch against its neighbours — translation to the
///     sewn barycentre, closed-form rotation clamped to α — driven by a priority
///     queue of how far each patch's neighbours moved (§5.3–5.4);
///  5. segmentation (§5.5), by growing: every patch starts as a chart of its own,
///     and the seams are tried in a threshold-independent order — the largest
///     spring length ratio of the rigid relaxation × 10^(1 − n·n), smallest first,
///     so that sharp features come last. A seam joins its two charts where the
///     merged chart, relaxed as one around it (as rigid as possible on the texture
///     control points, Y moved rigidly onto X first; charts/relax.h) and its gaps
///     closed, keeps every patch's area distortion within [1/(1+t), 1+t] and angle
///     distortion within 1+t on at least 95 % of its surface, folds nothing and
///     overlaps nothing. Then the seams left cut inside a chart (slits) are sewn
///     where it stays so. A patch whose own flattening misses the tolerance joins
///     only where it stays as it was. The unit is a whole seam: a half-sewn seam is
///     a slit that neither a painter nor a sewer wants;
///  6. overlap removal (§5.6): greedy clustering of single-patch charts along
///     the sewn seams, heaviest first, refusing a merge that would put two
///     overlapping patches in one chart (growing checks overlaps already, so this
///     only guards its result). The overlap test is the exact intersection area of
///     the patches' trimmed outlines in chart space;
///  7. adjustment (§5.7): the texture control points move by least squares
///     (with smoothness rows weighted as a Dirichlet energy in (u,v)) so that
///     both sides of every sewn spring meet at their common centre; repeated
///     until they do (growing's trials do the same within their window). A seam
///     whose closing would fold a patch (counted by the reported quadrature) or
///     overlap two is cut instead.
#include <vector>

#include "nurbs_atlas/seams.h"

namespace nurbs_atlas {

enum class Strictness { None = 0, Weak = 1, Strong = 2 };

struct ChartOptions {
    Strictness strictness = Strictness::None;
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< main texture direction (mapped to the atlas' +V)
    /// Deformation threshold t, the tolerance of the charts: sewing leaves every patch's area
    /// distortion within [1/(1+t), 1+t] and its angle distortion within 1+t on at least 95 % of
    /// its surface, without fold-over (a patch whose own flattening misses that is left as it
    /// was). Charts are as few as growing finds within it.
    double threshold = 0.1;
    bool removeOverlaps = true;
    double overlapTolerance = 1e-5;  ///< overlap area / smaller patch area above which two patches overlap
    int adjustRounds = 40;           ///< adjustment rounds at most
    double adjustTolerance = 1e-7;   ///< stop when every sewn gap is below this × chart size
    double adjustSmoothness = 1e-3;  ///< weight d of the smoothness rows relative to the data rows
    double relaxTolerance = 1e-6;    ///< a patch that moves less than this × its size is settled
};

enum class SeamState {
    Sewn = 0,
    CutSegmentation = 1,  ///< left cut by segmentation: sewing it would break the tolerance, fold or overlap
    CutOverlap = 2,       ///< its patches stayed in different charts to avoid an overlap
    CutOrientation = 3,   ///< it contradicted the orientation of the rest of its component
    CutSelf = 4,          ///< a patch meeting itself
    CutAdjustment = 5,    ///< closing its gap would fold a patch, deform it beyond the tolerance or overlap two
};
const char* seamStateName(SeamState s);
/// The state a seamStateName names; false (s unchanged) for any other text.
bool parseSeamState(const std::string& name, SeamState& s);

struct PatchPlacement {
    double rotation = 0.0;            ///< radians, applied after the mirror (the rigid placement)
    Eigen::Vector2d translation = Eigen::Vector2d::Zero();
    bool beyondTolerance = false;     ///< its own flattening leaves > 5 % of its area outside the tolerance
    bool mirrored = false;            ///< x → −x before rotating, to agree with its neighbours
    int orientation = 1;              ///< final sign of det J_T relative to (u,v)
    double alignedRotation = 0.0;     ///< rotation that points the patch's main direction along +V
    double alpha = 1e300;             ///< allowed |rotation − alignedRotation| (infinite for strictness none)
    Eigen::Vector2d mainDirection = Eigen::Vector2d::Zero();  ///< d of §5.2 in the patch's own texture space
    double size = 0.0;                ///< size of the patch (diagonal of its flattened bounding box)
    int chart = -1;
};

struct ChartStats {
    int cuts = 0;                     ///< seams segmentation left cut
    int trials = 0;                   ///< seams segmentation tried to sew (each a relaxation of what it joins)
    int overlapCuts = 0;              ///< seams cut by overlap removal
    int orientationCuts = 0;
    int adjustmentCuts = 0;           ///< seams cut because closing them would fold a patch or deform it beyond the tolerance
    int patchesBeyondTolerance = 0;   ///< patches whose own flattening leaves > 5 % of their area outside the tolerance
    int relaxations = 0;              ///< single-patch relaxation steps in all
    double longestRemaining = 0.0;    ///< longest sewn spring in the rigid placement (model units)
    double longestRemainingRatio = 0.0;  ///< its length / mean size of its two patches
    int adjustRounds = 0;
    double maxGapBefore = 0.0;        ///< largest sewn gap / chart size before adjustment
    double maxGapAfter = 0.0;         ///< and after
    int overlapsWithinCharts = 0;     ///< patch pairs in one chart that still overlap after adjustment (target 0)
    double secondsPlacement = 0.0, secondsSegmentation = 0.0, secondsOverlap = 0.0, secondsAdjust = 0.0;
};

struct ChartResult {
    std::vector<PatchPlacement> placements;
    std::vector<TextureSurface> textures;  ///< final texture NURBS per patch, in chart space (model units)
    std::vector<SeamState> seamStates;     ///< per seam of the graph
    std::vector<int> sewOrder;             ///< per seam: its place in the order charts grow in (segmentation), or -1
    std::vector<std::vector<int>> charts;  ///< patches of each chart, ascending; charts ordered by first patch
    ChartStats stats;
};

/// Builds the charts from each patch's texture NURBS (`textures`, in its own
/// flattened space, model units) and the sign of det J_T of each
/// (`orientations`, +1 or -1). Precondition: seams were built for this model.
ChartResult buildCharts(const Model& model, const std::vector<TextureSurface>& textures,
                        const std::vector<int>& orientations, const SeamGraph& seams,
                        const ChartOptions& options = {}, RunContext* context = nullptr);

/// The rotation bound of §5.2 for one texture: the area-weighted sum d of the
/// main direction projected into the tangent plane and mapped into texture
/// space (each sample normalised for Strong), and α = 2·arccos(|d| / area).
/// Returns d; `alpha` receives α (π when |d| = 0; infinite for None).
Eigen::Vector2d mainTextureDirection(const Patch& patch, const TextureSurface& texture,
                                     const Eigen::Vector3d& direction, Strictness strictness, double& alpha);

}  // namespace nurbs_atlas
