#pragma once
// Internal: the stages of buildCharts (charts.cpp calls them in this order) and what they share.
//
//   orientation.cpp   1. which patches are mirrored, so that every sewn seam keeps its orientation
//   placement.cpp     2–4. every patch placed rigidly (aligned, started, relaxed as one model)
//   segmentation.cpp  5. charts grown from single patches, seam by seam, within the tolerance
//   overlap.cpp       6. charts whose patches still overlap split by clustering
//   adjustment.cpp    7. the last gaps of every chart closed on its texture control points
//
// checks.cpp holds the tests the last three share (tolerance, fold-over, overlap), relax.h
// the relaxation of a chart as one.
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "nurbs_atlas/charts.h"

#include "charts/relax.h"
#include "grid_eval.h"
#include "polygon.h"

namespace nurbs_atlas::detail {

constexpr double kPi = 3.14159265358979323846;

/// The share of a patch's surface area that sewing may put outside the tolerance (paper
/// Fig. 7: most of the atlas inside the threshold; here every patch keeps 95 % of its area
/// inside, besides what its own flattening already leaves outside).
constexpr double kOutsideShare = 0.05;
/// A patch whose own flattening leaves more than kOutsideShare outside the tolerance joins a
/// chart only where at most this much more of its area ends outside the tolerance.
constexpr double kBeyondSlack = 0.01;

inline double wrapAngle(double a) {
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0.0) a += 2.0 * kPi;
    return a - kPi;
}

inline Eigen::Matrix2d rot(double a) {
    Eigen::Matrix2d r;
    r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    return r;
}

/// What every stage reads.
struct ChartInputs {
    const Model& model;
    const SeamGraph& g;
    const ChartOptions& opt;
    int threads;
    RunContext* context;  ///< cancellation and progress, or null
};

/// Charts as the components of the sewn seams: patches ascending, charts by their first patch.
std::vector<std::vector<int>> sewnComponents(const SeamGraph& g, const std::vector<SeamState>& states);
/// `out.charts` as the components of `out.seamStates`' sewn seams, and every placement's chart.
void assignCharts(const SeamGraph& g, ChartResult& out);

// ---- 1. Orientation ----------------------------------------------------------------------

/// Seam weights as keys for the spanning trees: in units of 1e-9 of the heaviest, so that
/// symmetric seams (equal up to rounding) tie exactly and go by index, whatever the model's scale.
std::vector<double> seamWeightKeys(const SeamGraph& g);

struct Orientation {
    std::vector<int> flip;                    ///< per patch: −1 mirrored, +1 not
    std::vector<std::vector<int>> patchSeams;  ///< per patch: its seams, self seams left out
};

/// A Prim walk over the heaviest seams, each patch's flip following its parent's; the
/// majority of each component (by area) keeps the file's orientation. Seams that cannot
/// keep theirs are cut (`out.seamStates`, `out.stats.orientationCuts`).
Orientation orientPatches(const SeamGraph& g, const std::vector<int>& orientations, ChartResult& out);

// ---- 2–4. Rigid placement ----------------------------------------------------------------

/// Every patch's texture moved rigidly (mirror, rotation θ, translation c) into chart space.
struct RigidPlacement {
    std::vector<TextureSurface> local;       ///< mirrored textures, before the rigid motion
    std::vector<Eigen::Vector2d> tA, tB;     ///< per spring: local texture coordinates of both ends
    SpringRows rows;                         ///< per spring: its ends' basis rows in any texture of their patches
    std::vector<char> active;                ///< per spring: its seam is sewn
    std::vector<std::vector<int>> incident;  ///< per patch: springs touching it (self seams left out)
    std::vector<double> theta, theta0, alpha, size;
    std::vector<Eigen::Matrix2d> R;          ///< rot(theta), kept with it
    std::vector<Eigen::Vector2d> c;
    int relaxations = 0;

    /// Spring s's end on side A (or B) as placed.
    Eigen::Vector2d end(const SeamGraph& g, int s, bool aSide) const {
        const Spring& sp = g.springs[s];
        const int p = aSide ? sp.a : sp.b;
        return R[p] * (aSide ? tA[s] : tB[s]) + c[p];
    }
    /// Spring s's length as placed over the mean size of its patches.
    double ratio(const SeamGraph& g, int s) const {
        const Spring& sp = g.springs[s];
        return (end(g, s, true) - end(g, s, false)).norm() / (0.5 * (size[sp.a] + size[sp.b]));
    }
};

/// Mirrors, aligns (main texture direction and its bound α per patch, in `out.placements`),
/// starts every component of the sewn seams along its maximum spanning tree (§5.1) and
/// relaxes the whole model rigidly (§5.4, then Gauss–Newton).
RigidPlacement placePatches(const ChartInputs& in, const std::vector<TextureSurface>& textures,
                            const std::vector<int>& orientations, const Orientation& orientation,
                            ChartResult& out);

// ---- Checks shared by segmentation, overlap removal and adjustment -------------------------

struct PatchHealth {
    long foldovers = 0;
    double outside = 0.0;  ///< share of the patch's surface area outside the tolerance
    double outside2 = 0.0;  ///< the share outside the second tolerance t2
    double within95 = 0.0;  ///< the smallest tolerance all but kOutsideShare of the area keeps
    std::vector<double> deviations;  ///< per cell sample, ascending: the tolerance it keeps
    std::vector<double> tail;        ///< tail[i]: the share of the area of samples i, i + 1, …

    /// The share of the area outside tolerance s (outside at t is outside(t)).
    double outsideAt(double s) const;
};

/// patchHealth's samples of one patch with what does not depend on the texture (every
/// texture of a patch shares its knots and weights): built once per patch.
struct HealthSamples {
    std::vector<double> u, v;           ///< sample parameters along each direction
    std::vector<char> cellU, cellV;     ///< whether a parameter is a cell centre (weighted for the share)
    std::vector<char> used;             ///< per sample (v-major): inside the trim, the surface of area there
    std::vector<Eigen::Vector4d> form;  ///< per sample: the surface's first fundamental form E, F, G and its area element
    GridBasis basisU, basisV;
};

HealthSamples healthSamples(const Patch& patch, const TextureSurface& texture);

/// Fold-overs of a texture and the share of the patch's area outside the tolerance t
/// (a quick check on a fixed set of samples, not the reported metric).
PatchHealth patchHealth(const HealthSamples& samples, const TextureSurface& texture, int orientation, double t,
                        double t2 = 0.0);
PatchHealth patchHealth(const Patch& patch, const TextureSurface& texture, int orientation, double t,
                        double t2 = 0.0);

/// Per patch, loop and segment: the (u,v) of the other sides' spring ends that lie on
/// it, in order along it. With them in, the outlines of two sewn patches have a vertex at
/// every spring point of their seam on both sides, so once the springs meet the two
/// polylines coincide there up to the sewn gap, not merely up to their chordal error.
using SpringPoints = std::vector<std::vector<std::vector<std::vector<Eigen::Vector2d>>>>;

/// The box of a texture's control points, which holds the texture.
Box2 hullOf(const TextureSurface& t);

/// Whether texture `t` cannot fold anywhere on the knot-span cell whose control points start at
/// (i0, j0): there its derivatives T_u and T_v are non-negative combinations of the control
/// points' differences along u and along v (where the cell's weights are equal: the texture is
/// polynomial there), so det(T_u, T_v) is a non-negative combination of the differences' cross
/// products; with each of those, times `orientation`, above 1e-4 of its two lengths the
/// determinant keeps its sign at every point of the cell, far beyond what rounding moves.
bool cannotFold(const TextureSurface& t, int i0, int j0, double orientation);

/// The tolerance, fold-over and overlap tests of sewn charts, against each patch as flattened.
class ChartChecks {
public:
    /// Measures every patch as flattened (`rigid.local`) and marks those beyond the
    /// tolerance in `placements` (`stats.patchesBeyondTolerance`).
    ChartChecks(const ChartInputs& in, const RigidPlacement& rigid, std::vector<PatchPlacement>& placements,
                ChartStats& stats);

    /// The tolerance the checks test (the threshold to begin with), and the larger ones the
    /// charts will still be tested at (`later`, ascending: the rest of the ladder and the
    /// threshold): re-measures every patch as flattened against them and marks those beyond
    /// the tolerance again.
    void setTolerance(double t, const std::vector<double>& later = {});

    /// Which patches of the multi-patch `groups` the textures fold (more than their own
    /// flattening does, at the nodes of the quadrature the atlas reports: growing and the
    /// final adjustment test the same), or deform beyond the tolerance on more than
    /// kOutsideShare of their area; the rest 0. A patch beyond the tolerance keeps the level
    /// its own flattening keeps on all but kOutsideShare of its area, and at the tolerance and
    /// each later one below that level at most kBeyondSlack more of its area outside than its
    /// own flattening: a join that passes passes at every later tolerance too. With `need`,
    /// per patch of the groups the least of the tolerance and the later ones at which its test
    /// passes with the same textures, infinite where it folds or passes at none. Without
    /// `exactFoldTest` only the samples are tested for fold-overs (a quick first test; the
    /// quadrature's nodes cost more).
    std::vector<char> broken(const std::vector<TextureSurface>& tex, const std::vector<std::vector<int>>& groups,
                             std::vector<double>* need = nullptr, bool exactFoldTest = true);
    /// Of the `candidates` (pairs of patches of one chart), those whose outlines overlap in
    /// `tex`: the exact intersection area of the trimmed outlines, two outlines counting as
    /// one seam within the band of their widest sewn gap. Only the candidates are outlined.
    /// With `limit`, only the first `limit` overlapping candidates (in their order) are
    /// sought, and only the patches of the candidates tested before they are found outlined.
    /// `active`: the sewn springs (those of the rigid placement where not given). `share`: the
    /// overlap allowed, a share of the smaller patch's area (below 0: the options'
    /// overlapTolerance).
    std::vector<std::pair<int, int>> overlapping(const std::vector<TextureSurface>& tex,
                                                 const std::vector<std::pair<int, int>>& candidates,
                                                 std::size_t limit = std::numeric_limits<std::size_t>::max(),
                                                 const std::vector<char>* active = nullptr, double share = -1.0) const;
    /// Pairs of one chart whose outlines overlap in `tex`; only the given charts are measured.
    std::vector<std::pair<int, int>> overlapsWithin(const std::vector<TextureSurface>& tex,
                                                    const std::vector<std::vector<int>>& charts) const;

private:
    double band(const std::vector<TextureSurface>& tex, int p, int q, const std::vector<char>& active) const;
    /// Whether patch p, beyond the tolerance, keeps at each of levels_[from..] below its own
    /// 95 % level at most kBeyondSlack more of its area outside than its own flattening.
    bool keepsOwnShare(int p, const PatchHealth& h, std::size_t from) const;
    /// The least later tolerance (levels_[1..]) at which patch p, failing the test now with
    /// deviations h, passes it; infinite if none.
    double leastPassing(int p, const PatchHealth& h) const;
    /// Fold-overs of texture `t` of patch p at the nodes of the quadrature the atlas reports
    /// (accumulateContinuous, 4 cells per span): the same count, from the texture alone. The
    /// nodes and the count of p's own flattening are made once, by the first caller (trials
    /// running side by side may test one patch).
    long exactFolds(int p, const TextureSurface& t);
    long countFolds(int p, const TextureSurface& t) const;  ///< exactFolds, its nodes made

    /// The patch's trimmed outline in the space of texture `t` of p (any: every texture of a
    /// patch shares its knots and weights): its boundary vertices and the spring points of the
    /// other sides, each a sum over its basis row, the rows made once, by the first caller.
    Region2 outline(int p, const TextureSurface& t) const;
    struct OutlineRows {
        std::vector<int> loopEnd;  ///< per loop: one past its last point
        std::vector<int> start;    ///< point k: entries start[k] … start[k + 1]
        std::vector<int> index;
        std::vector<double> value;
    };

    /// Of one patch, the nodes of that quadrature where it counts (inside the trim, the
    /// surface of non-zero area): built once, when first needed.
    struct FoldNodes {
        std::vector<char> counts;  ///< per node (v-major): whether it is counted
        GridBasis basisU, basisV;  ///< the texture's basis at the nodes
    };

    const ChartInputs& in_;
    const RigidPlacement& rigid_;
    std::vector<PatchPlacement>& placements_;
    ChartStats& stats_;
    double t_;
    std::vector<double> levels_;  ///< t_ and the later tolerances
    std::vector<HealthSamples> samples_;  ///< per patch: patchHealth's samples
    std::vector<PatchHealth> healthy_;    ///< per patch as flattened
    std::vector<long> ownFolds_;        ///< per patch: its own flattening's fold-overs by the quadrature, once needed
    std::vector<FoldNodes> foldNodes_;  ///< per patch, once needed
    std::unique_ptr<std::once_flag[]> foldOnce_;  ///< per patch: its nodes and own fold-overs made
    mutable std::vector<OutlineRows> outlineRows_;          ///< per patch, once needed
    mutable std::unique_ptr<std::once_flag[]> outlineOnce_;  ///< per patch: its outline's rows made
    SpringPoints springPoints_;
};

// ---- Adjustment of texture control points (§5.7) -------------------------------------------

/// The least-squares system of one patch's adjustment: rows at its sewn points and across
/// its self seam, factorised once. It depends on the patch's basis and on which of its
/// springs are sewn only, so it is cached across adjustments.
struct AdjustRows {
    std::vector<int> key;                    ///< the sewn incident springs it was built for
    std::vector<std::pair<int, bool>> sewn;  ///< (spring, this patch is side A)
    std::vector<int> self;                   ///< self-seam springs: both sides move alike
    Eigen::SparseMatrix<double> B;
    std::unique_ptr<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>> ldlt;
    bool ok = false;
    bool built = false;
};

struct AdjustContext {
    const ChartInputs& in;
    std::vector<AdjustRows>* cache;                   ///< per patch
    const std::vector<std::vector<int>>* incidentOf;  ///< per patch: its springs (both sides)
    const std::vector<std::vector<int>>* selfOf;      ///< per patch: its self-seam springs
    const SpringRows* rows;                           ///< per spring: its ends' basis rows
};

struct Adjusted {
    int rounds = 0;
    double gapBefore = 0.0, gapAfter = 0.0;  ///< largest sewn gap / size of its group
};

/// Moves the control points of the patches in `groups` by least squares so that both ends
/// of every active spring meet at their centre, repeated until the gaps are below the
/// tolerance. `groups` are components of the active springs (charts), or parts of them;
/// they restart from `start`, the other patches' textures are left as they are, and a
/// spring to one of those closes onto its fixed end. Gaps are measured relative to the
/// size of a patch's group.
Adjusted adjustTextures(const AdjustContext& ac, const std::vector<char>& active,
                        const std::vector<TextureSurface>& start, const std::vector<std::vector<int>>& groups,
                        double tolerance, int maxRounds, std::vector<TextureSurface>& textures);

// ---- 5–7. Segmentation, overlap removal, final adjustment ----------------------------------

/// Grows the charts (`out.seamStates`, `out.sewOrder`, `out.stats`) and returns every
/// patch's texture in chart space as growing leaves it.
std::vector<TextureSurface> growCharts(const ChartInputs& in, const AdjustContext& actx, RigidPlacement& rigid,
                                       ChartChecks& checks, ChartResult& out);

/// Splits the charts whose patches overlap in `grown` by greedy clustering along the
/// heaviest seams (§5.6); sets `out.charts` and every placement's chart.
void removeOverlaps(const ChartInputs& in, const std::vector<TextureSurface>& grown, RigidPlacement& rigid,
                    const ChartChecks& checks, ChartResult& out);

/// Closes the last gaps of every chart from `grown` into `out.textures`; where that folds
/// or overlaps, keeps the chart as grown, and where that fails too cuts the widest seam.
void adjustCharts(const ChartInputs& in, const AdjustContext& actx, const std::vector<TextureSurface>& grown,
                  const std::vector<std::vector<int>>& patchSeams, RigidPlacement& rigid, ChartChecks& checks,
                  ChartResult& out);

}  // namespace nurbs_atlas::detail
