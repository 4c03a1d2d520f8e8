#include "nurbs_atlas/texture_fit.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>

#include "basis_row.h"

namespace nurbs_atlas {

TextureSurface textureLike(const NurbsSurface& s, std::vector<Eigen::Vector2d> points) {
    TextureSurface t;
    t.orderU = s.orderU;
    t.orderV = s.orderV;
    t.countU = s.countU;
    t.countV = s.countV;
    t.knotsU = s.knotsU;
    t.knotsV = s.knotsV;
    t.weights = s.weights;
    t.points = std::move(points);
    return t;
}

namespace {

/// Diagonal of the bounding box of the active flattened samples: the size fit errors are relative to.
double flatSize(const FlattenResult& flat) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
    for (std::size_t id = 0; id < flat.flat.size(); ++id)
        if (flat.active[id]) {
            lo = lo.cwiseMin(flat.flat[id]);
            hi = hi.cwiseMax(flat.flat[id]);
        }
    return std::max((hi - lo).norm(), 1e-300);
}

/// Weight of the rows tying a pole's control points, relative to the mean diagonal of BᵀB.
constexpr double kTieWeight = 1e4;

/// One least-squares fit on the spline space of `s` (its knots and weights).
FitResult fitOnBasis(const NurbsSurface& s, const FlattenResult& flat, const FitOptions& opt) {
    const int n = s.countU * s.countV;
    std::vector<Eigen::Triplet<double>> rows;
    std::vector<int> sampleIds;
    std::vector<std::pair<int, double>> row;
    int m = 0;
    const auto collapsed = detail::collapsedEdges(s);
    for (std::size_t k = 0; k < flat.params.size(); ++k) {
        if (!flat.active[k]) continue;
        if (detail::onCollapsedEdge(s, collapsed, flat.params[k].x(), flat.params[k].y())) continue;
        detail::rationalBasisRow(s, flat.params[k].x(), flat.params[k].y(), row);
        for (const auto& [col, R] : row) rows.emplace_back(m, col, R);
        sampleIds.push_back(static_cast<int>(k));
        ++m;
    }
    if (m == 0) {  // nothing kept to fit (cannot happen for a patch that validates)
        FitResult none;
        none.texture = textureLike(s, std::vector<Eigen::Vector2d>(n, Eigen::Vector2d::Zero()));
        none.maxError = none.rmsError = INFINITY;
        return none;
    }
    Eigen::SparseMatrix<double> B(m, n);
    B.setFromTriplets(rows.begin(), rows.end());
    Eigen::SparseMatrix<double> A = (B.transpose() * B).pruned();
    double meanDiag = 0.0;
    for (int k = 0; k < n; ++k) meanDiag += A.coeff(k, k);
    meanDiag = std::max(meanDiag / n, 1e-300);
    // Smoothness rows: first differences of neighbouring control points.
    const Eigen::SparseMatrix<double> D = detail::differenceMatrix(s);
    A += (opt.smoothness * meanDiag) * Eigen::SparseMatrix<double>(D.transpose() * D);
    // Poles stay points: their grid samples are left out above, their control points tied.
    const Eigen::SparseMatrix<double> Tie = detail::tieMatrix(s.countU, s.countV, collapsed);
    if (Tie.rows() > 0) A += (kTieWeight * meanDiag) * Eigen::SparseMatrix<double>(Tie.transpose() * Tie);
    Eigen::MatrixXd rhs(m, 2);
    for (int r = 0; r < m; ++r) rhs.row(r) = flat.flat[sampleIds[r]].transpose();
    const Eigen::MatrixXd Btr = B.transpose() * rhs;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    Eigen::MatrixXd T = ldlt.solve(Btr);
    std::vector<Eigen::Vector2d> pts(n);
    for (int k = 0; k < n; ++k) pts[k] = T.row(k).transpose();
    FitResult out;
    out.texture = textureLike(s, std::move(pts));
    out.samples = m;
    const double size = flatSize(flat);  // errors are relative to the size of the flattening
    double sum2 = 0.0, worst = 0.0;
    for (int id : sampleIds) {
        const double e = (out.texture.evaluatePoint(flat.params[id].x(), flat.params[id].y()) - flat.flat[id]).norm();
        sum2 += e * e;
        worst = std::max(worst, e);
    }
    out.maxError = worst / size;
    out.rmsError = m > 0 ? std::sqrt(sum2 / m) / size : 0.0;
    return out;
}

/// Midpoints of the spans (in one direction) holding a sample whose error exceeds `limit`.
std::vector<double> spansToSplit(const TextureSurface& tex, const FlattenResult& flat, bool alongU, double limit,
                                 int maxSpans, const std::array<bool, 4>& collapsed) {
    const std::vector<double>& k = alongU ? tex.knotsU : tex.knotsV;
    const int order = alongU ? tex.orderU : tex.orderV, count = alongU ? tex.countU : tex.countV;
    std::vector<double> distinct;
    for (int i = order - 1; i <= count; ++i)
        if (distinct.empty() || k[i] > distinct.back()) distinct.push_back(k[i]);
    const int spans = static_cast<int>(distinct.size()) - 1;
    if (spans <= 0) return {};
    std::vector<char> split(static_cast<std::size_t>(std::max(spans, 0)), 0);
    for (std::size_t id = 0; id < flat.params.size(); ++id) {
        if (!flat.active[id] || detail::onCollapsedEdge(tex, collapsed, flat.params[id].x(), flat.params[id].y()))
            continue;
        const double e = (tex.evaluatePoint(flat.params[id].x(), flat.params[id].y()) - flat.flat[id]).norm();
        if (e <= limit) continue;
        const double t = alongU ? flat.params[id].x() : flat.params[id].y();
        const int span = std::clamp(static_cast<int>(std::upper_bound(distinct.begin(), distinct.end(), t) - distinct.begin()) - 1, 0, spans - 1);
        split[span] = 1;
        // A sample on a knot belongs to both spans.
        if (span > 0 && t == distinct[span]) split[span - 1] = 1;
    }
    std::vector<double> out;
    for (int a = 0; a < spans && spans + static_cast<int>(out.size()) < maxSpans; ++a)
        if (split[a]) out.push_back(0.5 * (distinct[a] + distinct[a + 1]));
    return out;
}

/// Samples per direction a refit of a stretched texture takes from its flattening.
constexpr int kDenseFitCells = 64;

/// The flattening `f` sampled `k` times finer, as a fit reads it (no 3D points, no springs):
/// each new vertex's (u,v) and flat position bilinear between its cell's corners; kept
/// where its cell is.
FlattenResult densified(const FlattenResult& f, int k) {
    FlattenResult d;
    d.cellsU = f.cellsU * k;
    d.cellsV = f.cellsV * k;
    const std::size_t nv = static_cast<std::size_t>(d.cellsU + 1) * (d.cellsV + 1);
    d.params.resize(nv);
    d.flat.resize(nv);
    d.active.assign(nv, 0);
    d.activeCell.assign(static_cast<std::size_t>(d.cellsU) * d.cellsV, 0);
    d.weld.resize(nv);
    d.orientation = f.orientation;
    auto at = [&](const FlattenResult& r, int i, int j) { return static_cast<std::size_t>(j) * (r.cellsU + 1) + i; };
    for (int j = 0; j <= d.cellsV; ++j)
        for (int i = 0; i <= d.cellsU; ++i) {
            const int ci = std::min(i / k, f.cellsU - 1), cj = std::min(j / k, f.cellsV - 1);
            const double a = static_cast<double>(i - ci * k) / k, b = static_cast<double>(j - cj * k) / k;
            const std::size_t v = at(d, i, j);
            auto mix = [&](const std::vector<Eigen::Vector2d>& x) -> Eigen::Vector2d {
                return (1 - a) * (1 - b) * x[at(f, ci, cj)] + a * (1 - b) * x[at(f, ci + 1, cj)] +
                       (1 - a) * b * x[at(f, ci, cj + 1)] + a * b * x[at(f, ci + 1, cj + 1)];
            };
            d.params[v] = mix(f.params);
            d.flat[v] = mix(f.flat);
            d.weld[v] = static_cast<int>(v);
        }
    for (int j = 0; j < d.cellsV; ++j)
        for (int i = 0; i < d.cellsU; ++i) {
            if (!f.activeCell[(j / k) * f.cellsU + i / k]) continue;
            d.activeCell[static_cast<std::size_t>(j) * d.cellsU + i] = 1;
            for (int c = 0; c < 4; ++c) d.active[at(d, i + (c & 1), j + (c >> 1))] = 1;
        }
    return d;
}

}  // namespace

FitResult fitTextureSurface(const Patch& patch, const FlattenResult& flat, const FitOptions& opt) {
    NurbsSurface basis = patch.surface;
    const auto collapsed = detail::collapsedEdges(basis);
    FitResult best = fitOnBasis(basis, flat, opt);
    if (!opt.refine) return best;
    // At least two samples per span keep the refined fit determined by data.
    const int maxSpansU = std::max(1, flat.cellsU / 2), maxSpansV = std::max(1, flat.cellsV / 2);
    int addedU = 0, addedV = 0;
    const double limit = opt.tolerance * flatSize(flat);
    for (int round = 0; round < opt.maxRounds && best.maxError > opt.tolerance; ++round) {
        const auto su = spansToSplit(best.texture, flat, true, limit, maxSpansU, collapsed);
        const auto sv = spansToSplit(best.texture, flat, false, limit, maxSpansV, collapsed);
        if (su.empty() && sv.empty()) break;
        for (double t : su) insertKnot(basis, true, t);
        for (double t : sv) insertKnot(basis, false, t);
        addedU += static_cast<int>(su.size());
        addedV += static_cast<int>(sv.size());
        FitResult next = fitOnBasis(basis, flat, opt);
        next.insertedKnotsU = addedU;
        next.insertedKnotsV = addedV;
        best = std::move(next);
    }
    return best;
}

}  // namespace nurbs_atlas

namespace nurbs_atlas {

bool refineStretched(const Patch& patch, const FlattenOptions& flatten, const FitOptions& fit, FlattenResult& flat,
                     FitResult& result) {
    // The paper's solver is kept as published. Only a trimmed patch: what a finer grid
    // mends is a trim narrower than a cell; an untrimmed patch that stretches (a closed
    // sphere flattened whole) does so at any grid, and would pay three finer flattenings
    // for nothing.
    if (flatten.solver != FlattenSolver::Newton || !patch.isTrimmed()) return false;
    // One quadrature cell per knot span (at least 32 per direction): enough to see a
    // texture that misses the flattening by more than the 5 % asked of every patch.
    auto measure = [&](const FitResult& f, double orientation) {
        DistortionAccumulator acc;
        accumulateContinuous(patch, f.texture, acc, 1, orientation);
        return acc.finish();
    };
    auto worse = [](const DistortionMetrics& a, const DistortionMetrics& b) {
        return a.foldovers > b.foldovers || (a.foldovers == b.foldovers && a.l2Stretch > b.l2Stretch);
    };
    DistortionMetrics best = measure(result, flat.orientation);
    if (best.l2Stretch <= kRefineStretch) return false;
    bool replaced = false;
    const int cells = std::max(flat.cellsU, flat.cellsV);
    // First the same flattening, sampled kDenseFitCells per direction (bilinear within its
    // cells, fold-free where they are): a texture of high order that the grid's samples leave
    // undetermined between them folds there, and more samples of the same flattening mend
    // that for the cost of a fit, where a finer flattening costs a relaxation of its grid
    // (docs/method.md, step 7).
    if (flat.foldovers == 0 && cells < kDenseFitCells) {
        const FlattenResult dense = densified(flat, (kDenseFitCells + cells - 1) / cells);
        FitResult r = fitTextureSurface(patch, dense, fit);
        const DistortionMetrics m = measure(r, dense.orientation);
        if (worse(best, m)) {
            best = m;
            result = std::move(r);
            replaced = true;
        }
        if (best.foldovers == 0 && best.l2Stretch <= kRefineStretch) return replaced;
    }
    FlattenResult previous = flat;
    for (int factor : {2, 4, 8}) {
        FlattenOptions finer = flatten;
        finer.gridCells = std::min(512, factor * cells);
        FlattenResult f = flattenPatch(patch, finer, previous);  // each grid starts from the last
        FitResult r = fitTextureSurface(patch, f, fit);
        const DistortionMetrics m = measure(r, f.orientation);
        previous = f;
        if (worse(best, m)) {
            best = m;
            flat = std::move(f);
            result = std::move(r);
            replaced = true;
        }
        if (best.foldovers == 0 && best.l2Stretch <= kRefineStretch) break;
    }
    return replaced;
}

std::vector<FitResult> fitTextures(const Model& model, std::vector<FlattenResult>& flats, const FlattenOptions& flatten,
                                   const FitOptions& fit, RunContext* context) {
    const int n = static_cast<int>(flats.size());
    std::vector<FitResult> fits(n);
    parallelFor(n, context ? context->threads() : 0, context, [&](int p) {
        fits[p] = fitTextureSurface(model.patches[p], flats[p], fit);
        refineStretched(model.patches[p], flatten, fit, flats[p], fits[p]);
    });
    if (context) context->throwIfCancelled();
    return fits;
}

ModelTexture textureModel(const Model& model, const FlattenOptions& flatten, const FitOptions& fit, RunContext* context) {
    std::vector<FlattenResult> flats = flattenModel(model, flatten, context);
    std::vector<FitResult> fits = fitTextures(model, flats, flatten, fit, context);
    ModelTexture out;
    out.patches.resize(flats.size());
    std::vector<DistortionSummary> summary(flats.size());
    parallelFor(static_cast<int>(flats.size()), context ? context->threads() : 0, context, [&](int i) {
        PatchTexture& p = out.patches[i];
        p.flat = std::move(flats[i]);
        p.fit = std::move(fits[i]);
        DistortionAccumulator acc;
        accumulateContinuous(model.patches[i], p.fit.texture, acc, 4, p.flat.orientation);
        p.metrics = acc.finish();
        summary[i] = DistortionSummary(acc);
    });
    DistortionSummary all;
    for (const auto& a : summary) all.merge(a);  // in patch order: deterministic
    out.overall = all.finish();
    return out;
}

}  // namespace nurbs_atlas
