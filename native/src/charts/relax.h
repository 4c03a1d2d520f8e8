#pragma once
// Internal: a chart of several patches relaxed as one, on its texture NURBS' control points.
//
// Each patch's texture T_p(u,v) = Σ R_i(u,v) P_i is linear in its control points (the
// weights are the surface's). The as-rigid-as-possible energy of a chart,
//
//     Σ_p ∫_p |J_T G⁻¹ − Q|² dA  +  κ Σ_springs |T_a(uvA) − T_b(uvB)|²,
//
// (G the surface's Jacobian in an orthonormal frame of its tangent plane, so J_T G⁻¹ is
// the map from the surface to the texture; Q the nearest rotation, a reflection for a
// mirrored patch), is minimised by alternating the rotations (local) and one sparse
// solve for every control point of the chart (global, factorised once). Strain is shared
// across the sewn seams instead of piling up next to them, and the gaps the rigid
// placement leaves are closed up to 1/κ of what the patches would have to stretch.
#include <array>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include <Eigen/Sparse>

#include "nurbs_atlas/model.h"
#include "nurbs_atlas/seams.h"

namespace nurbs_atlas::detail {

/// One quadrature point of a patch's energy: the two columns of D = [∂R/∂u ∂R/∂v] G⁻¹ on
/// its control points (RigidEnergy::index and ::coeff from `first`, `count` of them), and its
/// surface area.
struct RigidSample {
    int first = 0, count = 0;
    double weight = 0.0;
    double ownAngle = 0.0;  ///< angle of the rotation nearest to the energy's own texture here
};

/// A patch's part of the energy, independent of where the patch lies or which chart holds it.
struct RigidEnergy {
    int count = 0;                    ///< control points of the texture
    std::vector<RigidSample> samples;
    std::vector<int> index;               ///< the samples' control points, one run per sample
    std::vector<Eigen::Vector2d> coeff;   ///< with D's two columns there
    std::array<bool, 4> poles{};         ///< which domain edges collapse to a point (collapsedEdges)
    double area = 0.0;                ///< Σ w: the patch's surface area
    double trace = 0.0;               ///< of A

    /// The energy's matrix A = Σ w D Dᵀ (count × count), the ties' TᵀT (the rows T that keep a
    /// pole one point), the smoothness rows' DᵀD (differenceMatrix) and the diagonal on one
    /// pattern (their union, by columns, rows sorted): a relaxation's block of the patch is
    /// A + μ (kTie TᵀT + kSmooth DᵀD + kDiagonal I), μ its window's mean diagonal.
    std::vector<int> blockStart;  ///< column j: entries blockStart[j] … blockStart[j + 1]
    std::vector<int> blockRow;
    std::vector<double> blockA, blockSmooth;
    std::vector<double> blockTie;  ///< empty where the patch has no pole
};

/// The energy of `patch` for textures with the basis of `texture`, on `cells` × `cells`
/// Chebyshev nodes of its kept domain inside the trim; `texture` itself (its own
/// flattening, with `orientation` as in relaxChart) is where rotations are measured from.
RigidEnergy rigidEnergy(const Patch& patch, const NurbsSurfaceT<2>& texture, int orientation, int cells = 12);

/// Per spring, the rational basis rows of its two ends in their patches' textures. Every
/// texture a patch has while charts are made (flattened, placed, relaxed, adjusted) shares
/// its knots and weights, so the rows, built once, evaluate any of them: a sum over the
/// end's control points instead of a knot search and a basis evaluation each time.
struct SpringRows {
    std::vector<int> start;  ///< end e = 2 s (side A) or 2 s + 1 (side B): entries start[e] … start[e + 1]
    std::vector<int> index;
    std::vector<double> value;

    /// Spring s's end on side A (or B) in texture t (of that end's patch).
    Eigen::Vector2d at(const NurbsSurfaceT<2>& t, int s, bool aSide) const {
        const int e = 2 * s + (aSide ? 0 : 1);
        Eigen::Vector2d x = Eigen::Vector2d::Zero();
        for (int k = start[e]; k < start[e + 1]; ++k) x += value[k] * t.points[index[k]];
        return x;
    }
    /// Appends spring s's end (control point index + `offset`, value × `scale`) to `row`.
    void appendRow(int s, bool aSide, int offset, double scale, std::vector<std::pair<int, double>>& row) const {
        const int e = 2 * s + (aSide ? 0 : 1);
        for (int k = start[e]; k < start[e + 1]; ++k) row.emplace_back(offset + index[k], scale * value[k]);
    }
};

/// The rows of every spring of `g` in `textures` (one per patch).
SpringRows springRows(const SeamGraph& g, const std::vector<NurbsSurfaceT<2>>& textures);

/// Per seam, its springs' part of a relaxation's matrix without κ: Σ r rᵀ over the springs'
/// rows r, in blocks on the control points of its two patches. Summed over the seam once,
/// a trial adds a few hundred entries per seam instead of each spring's (order²)² products
/// (a spring inside a trimmed face's domain has a full row of order² entries). Each seam's
/// blocks are made the first time a relaxation needs them, once, whichever thread asks.
class SeamTerms {
public:
    struct Entry {
        int row, col;
        double value;
    };
    /// Patches a < b of the seam: aa on a's points, bb on b's, ab with rows on a and columns
    /// on b (ba is its transpose). A self seam has only aa, of its rows rA − rB.
    struct Blocks {
        std::vector<Entry> aa, ab, bb;
    };

    SeamTerms(const SeamGraph& g, const SpringRows& rows);
    const Blocks& of(int seam) const;

private:
    const SeamGraph& g_;
    const SpringRows& rows_;
    mutable std::vector<Blocks> blocks_;
    mutable std::unique_ptr<std::once_flag[]> once_;
};

/// Per patch, the rotation the alignment allows (§5.2): the local rotations of the chart
/// turn each patch's own texture by θ0 ± α at most (α ≥ π: free).
struct RotationBound {
    const std::vector<double>& theta0;
    const std::vector<double>& alpha;
};

struct RelaxOptions {
    int iterations = 8;  ///< local/global iterations at most
    /// They stop once an iteration moves no control point by more than this share of the
    /// window's size (its control points' box diagonal). Tight, because a trial's verdict
    /// moves with how far its relaxation gets (docs/benchmark.md, Known shortfalls).
    double tolerance = 1e-4;
    double seamStiffness = 100.0;  ///< κ per spring, against the energy of the surface's area
};

/// Relaxes the textures of `group` (one chart, or part of one) in place, sewn by the
/// `springs` of `g`; a spring's end on a patch outside the group is held where it is.
/// `orientation` per patch: +1 where the texture keeps the surface's orientation, −1 where
/// it mirrors it. Returns false (textures unchanged) when the system cannot be solved.
/// `terms` are `rows`' SeamTerms; `springs` hold every spring of each seam they touch.
bool relaxChart(const SeamGraph& g, const SpringRows& rows, const SeamTerms& terms, const std::vector<int>& group,
                const std::vector<int>& springs,
                const std::vector<RigidEnergy>& energy, const std::vector<int>& orientation,
                const RotationBound& bound, const RelaxOptions& opt, std::vector<NurbsSurfaceT<2>>& textures);

}  // namespace nurbs_atlas::detail
