#pragma once
/// \file metrics.h
/// Distortion of a texture map, one definition computed two ways: on the
/// continuous map (quadrature of the texture NURBS over the trimmed domain) and
/// on any triangle mesh with UVs (so Blender's own unwraps are measured by the
/// same code).
///
/// For the map from texture space to the surface, J = J_S · J_T⁻¹ (3×2), with
/// singular values Γ ≥ γ. After scaling the texture so that its total area
/// equals the surface's (Sander et al. 2001):
///   L2 stretch  = sqrt( Σ (Γ²+γ²)/2 · dA / Σ dA ),  L∞ stretch = max Γ,   (1 is ideal)
///   area distortion σ = Γγ (surface area per texture area): mean of max(σ, 1/σ) and max,
///   angle distortion Γ/γ: mean and max,
/// dA the surface area element, and fold-overs where det J_T has the wrong sign.

#include <array>
#include <cmath>
#include <vector>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

/// Bins of a distortion histogram (paper Fig. 7): values from 1 upwards, the
/// last bin open. `fraction[k]` is the share of surface area with a value in
/// [edges[k], edges[k+1]).
struct Histogram {
    std::vector<double> edges;
    std::vector<double> fraction;
};

struct DistortionMetrics {
    double l2Stretch = 1.0, lInfStretch = 1.0;
    double areaMean = 1.0, areaMax = 1.0;    ///< of max(σ, 1/σ), σ normalised
    double angleMean = 1.0, angleMax = 1.0;  ///< of Γ/γ
    double area3D = 0.0, area2D = 0.0;       ///< totals (model units²)
    long samples = 0;                        ///< quadrature points or triangles measured
    long foldovers = 0;                      ///< samples with flipped orientation
    long degenerate = 0;                     ///< samples of non-zero surface area but zero texture area
    Histogram areaHistogram, angleHistogram;
};

/// Collects samples; finish() normalises with the totals. Merging is in order,
/// so the result is independent of how work was split.
class DistortionAccumulator {
public:
    /// One sample: surface Jacobian J_S (3×2), texture Jacobian J_T (2×2), the
    /// measure of the sample in the common parameter space, and the expected
    /// orientation sign of det J_T (+1, or -1 for a mirrored patch).
    void add(const Eigen::Matrix<double, 3, 2>& JS, const Eigen::Matrix2d& JT, double measure, double orientation = 1.0);
    void merge(const DistortionAccumulator& other);
    DistortionMetrics finish() const;
    bool empty() const { return samples_.empty(); }
    /// Room for `more` samples beyond those held (a caller that knows how many will come).
    void reserve(std::size_t more) { samples_.reserve(samples_.size() + more); }

private:
    friend class DistortionSummary;
    friend void accumulateContinuous(const Patch&, const NurbsSurfaceT<2>&, DistortionAccumulator&, int, double);
    /// A sample from the terms `add` computes from its Jacobians (metrics.cpp: `stretchTerms`).
    void addTerms(double cross, double det, double big, double small, double measure, double orientation);
    struct Sample {
        double big, small, area3D, area2D;
    };
    std::vector<Sample> samples_;
    long foldovers_ = 0, degenerate_ = 0;
};

/// Quadrature of the continuous map of `texture` on `patch` over its trimmed
/// domain: `cellsPerSpan` cells per knot span (at least 32 in all per direction),
/// 3×3 Gauss points per cell, points outside the trim skipped.
void accumulateContinuous(const Patch& patch, const NurbsSurfaceT<2>& texture, DistortionAccumulator& acc,
                          int cellsPerSpan = 4, double orientation = 1.0);

/// The same on a triangle mesh with one UV per vertex (positions n×3, uvs n×2,
/// triangles counter-clockwise seen from the front). Zero-area 3D triangles are skipped.
void accumulateMesh(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector2d>& uvs,
                    const std::vector<std::array<int, 3>>& triangles, DistortionAccumulator& acc, double orientation = 1.0);

/// What the metrics of many accumulators need, without their samples: the
/// model-wide figures of an atlas of any size in little memory. Stretch, angle
/// distortion (scale-free), maxima, counts and totals are exact; the mean and the
/// histogram of the area distortion, which depend on the model-wide normalisation,
/// are summed per bin of 1/256 octave of σ, so that only the bin holding σ = 1
/// after normalisation is approximated (by the larger of its two sides' sums: an
/// error below 0.3 % of that bin's share). Merging in order gives the same result
/// however work was split.
class DistortionSummary {
public:
    DistortionSummary() = default;
    explicit DistortionSummary(const DistortionAccumulator& acc);
    void merge(const DistortionSummary& other);
    DistortionMetrics finish() const;
    /// The shares of surface area whose area distortion max(σ, 1/σ) (normalised as in
    /// finish()) and whose angle distortion Γ/γ stay within `limit`, to 1/256 octave.
    std::array<double, 2> within(double limit) const;

private:
    struct Bin {
        long key;              ///< floor(256 · log2 σ)
        double area3D, sigmaArea, areaOverSigma;  ///< Σ dA, Σ σ dA, Σ dA / σ
    };
    std::vector<Bin> bins_;    ///< sorted by key
    std::vector<double> angleWeights_;  ///< Σ dA per bin of the angle histogram
    std::vector<std::pair<long, double>> angleBins_;  ///< (floor(256 · log2 Γ/γ), Σ dA), sorted by key
    double area3D_ = 0, area2D_ = 0, stretch_ = 0, angle_ = 0, bigMax_ = 0, angleMax_ = 0;
    double sigmaMin_ = INFINITY, sigmaMax_ = 0;
    long samples_ = 0, foldovers_ = 0, degenerate_ = 0;
    bool infinite_ = false;    ///< a sample without texture area (σ infinite)
};

namespace detail {
/// The bin of `value` in `h`: the last edge at or below it; the first bin below the first
/// edge, the last for infinity and NaN.
long histogramBin(const Histogram& h, double value);
/// floor(256 · log2 x) for a finite x > 0, equal to what std::log2 gives: the summary's bin of x.
long octaveKey(double x);
}  // namespace detail

class JsonWriter;
/// The metrics as one JSON object (the same field names in every report).
void writeJson(JsonWriter& w, const DistortionMetrics& m);

DistortionMetrics continuousDistortion(const Patch& patch, const NurbsSurfaceT<2>& texture, int cellsPerSpan = 4,
                                       double orientation = 1.0);

}  // namespace nurbs_atlas
