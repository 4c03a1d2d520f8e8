#pragma once
/// \file texture_fit.h
/// The texture NURBS of a patch (paper §4.3): the patch's orders, knots and
/// weights, 2D control points least-squares fitted to the flattened grid with
/// the rational basis R_ij(u,v) = N_i(u) N_j(v) w_ij / Σ N N w.
///
/// Beyond the paper: the patch's own spline space often cannot follow the
/// flattening (the arc-length map of a rational quarter circle is not rational
/// of degree 2: the best fit stretches 0.90–1.27). Where the fit error exceeds
/// the tolerance, knots are inserted exactly (Boehm) into the spans that need
/// them, so the texture keeps the patch's orders and its rational denominator
/// Σ N N w (refined weights describe the same function) on a superset of its
/// knots, and is evaluated at the same (u,v) as the patch. `refine = false`
/// keeps the paper's identical knots.

#include "nurbs_atlas/flatten.h"
#include "nurbs_atlas/metrics.h"

namespace nurbs_atlas {

struct FitOptions {
    /// Weight of the smoothness rows d·(T_ij − T_i+1,j), d·(T_ij − T_i,j+1),
    /// relative to the mean diagonal of BᵀB. Keeps the fit well posed where
    /// control points outnumber samples or have no sample in their support.
    double smoothness = 1e-7;
    bool refine = true;         ///< insert knots where the patch's own knots cannot follow the flattening
    double tolerance = 5e-5;    ///< target max fit error / size of the flattening
    int maxRounds = 4;          ///< refinement rounds (each halves the spans that miss the target)
};

struct FitResult {
    TextureSurface texture;
    int samples = 0;         ///< active grid samples used
    double maxError = 0.0;   ///< max |T(u_k,v_k) − t_k| / size of the flattening (bbox diagonal)
    double rmsError = 0.0;   ///< RMS of the same
    int insertedKnotsU = 0;  ///< knots added to the patch's own (0 = identical knots)
    int insertedKnotsV = 0;
};

/// Fits the texture NURBS to `flat` (the flattened samples of `patch`).
FitResult fitTextureSurface(const Patch& patch, const FlattenResult& flat, const FitOptions& options = {});

/// The L2 stretch of a patch's own texture above which refineStretched() tries finer grids.
constexpr double kRefineStretch = 1.05;

/// Where the texture fitted on `flat` stretches beyond kRefineStretch (a slot or strip of
/// the trim narrower than a grid cell, between whose samples the fit is free to fold),
/// fits the texture again to the same flattening sampled at least 64 times a direction
/// (bilinear within its cells; `flat` stays as it is), and where that is not within it
/// either, flattens and fits `patch` again on grids 2, 4 and 8 times as fine (at most 512
/// cells; a finer grid is not always better, hence the sequence) until one is; keeps the
/// result with the fewest folded samples, then the least stretch; for trimmed patches and
/// the default solver only (the paper's stays as published). Returns whether `result`
/// (and perhaps `flat`) was replaced.
bool refineStretched(const Patch& patch, const FlattenOptions& flatten, const FitOptions& fit, FlattenResult& flat,
                     FitResult& result);

/// Every patch's texture NURBS fitted to its flattening `flats[p]` (fitTextureSurface), and
/// refined where it stretches (refineStretched, which may replace `flats[p]`): the fitting
/// stage of the atlas and of textureModel, in parallel on context.threads() workers; the
/// same result for any thread count.
std::vector<FitResult> fitTextures(const Model& model, std::vector<FlattenResult>& flats, const FlattenOptions& flatten,
                                   const FitOptions& fit, RunContext* context = nullptr);

/// One patch flattened, its texture NURBS fitted, and the continuous distortion of that texture.
struct PatchTexture {
    FlattenResult flat;
    FitResult fit;
    DistortionMetrics metrics;
};

struct ModelTexture {
    std::vector<PatchTexture> patches;
    DistortionMetrics overall;  ///< all patches measured together (one normalisation)
};

/// Flatten, fit and measure every patch, in parallel on context.threads()
/// workers; the same result for any thread count. Validates the model first.
ModelTexture textureModel(const Model& model, const FlattenOptions& flatten = {}, const FitOptions& fit = {},
                          RunContext* context = nullptr);

/// A texture surface with the patch's orders, knots and weights and the given control points.
TextureSurface textureLike(const NurbsSurface& s, std::vector<Eigen::Vector2d> points);

}  // namespace nurbs_atlas
