#include <catch2/catch.hpp>

#include "fixtures.h"
#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/tessellate.h"
#include "nurbs_atlas/texture_fit.h"

using namespace nurbs_atlas;
using namespace fixtures;

TEST_CASE("an affine map with known singular values gives exactly those", "[metrics]") {
    // J = J_S J_T⁻¹ with singular values 2 and 0.5 (area preserving: no normalisation effect).
    const double c = std::cos(0.3), s = std::sin(0.3);
    Eigen::Matrix<double, 3, 2> JS;
    JS << 2 * c, -0.5 * s, 2 * s, 0.5 * c, 0, 0;  // a rotation of diag(2, 0.5), embedded in 3D
    const Eigen::Matrix2d JT = Eigen::Matrix2d::Identity();
    DistortionAccumulator acc;
    acc.add(JS, JT, 1.0);
    const DistortionMetrics m = acc.finish();
    CHECK(m.lInfStretch == Approx(2.0).epsilon(1e-14));
    CHECK(m.l2Stretch == Approx(std::sqrt((4.0 + 0.25) / 2.0)).epsilon(1e-14));
    CHECK(m.angleMax == Approx(4.0).epsilon(1e-14));
    CHECK(m.areaMean == Approx(1.0).epsilon(1e-14));
    // The same through a non-trivial texture Jacobian: J_S = J · J_T.
    Eigen::Matrix2d T;
    T << 1.5, 0.4, -0.2, 0.9;
    Eigen::Matrix<double, 3, 2> JS2 = JS * T;
    DistortionAccumulator acc2;
    acc2.add(JS2, T, 1.0);
    const DistortionMetrics m2 = acc2.finish();
    CHECK(m2.lInfStretch == Approx(2.0).epsilon(1e-13));
    CHECK(m2.angleMean == Approx(4.0).epsilon(1e-13));
    // Scale does not matter after normalisation: a texture twice as big gives the same figures.
    DistortionAccumulator acc3;
    acc3.add(JS, 2.0 * JT, 1.0);
    CHECK(acc3.finish().lInfStretch == Approx(2.0).epsilon(1e-14));
    // Area distortion: diag(2, 2) against half the area elsewhere.
    Eigen::Matrix<double, 3, 2> big;
    big << 2, 0, 0, 2, 0, 0;
    Eigen::Matrix<double, 3, 2> unit;
    unit << 1, 0, 0, 1, 0, 0;
    DistortionAccumulator a4;
    a4.add(big, JT, 1.0);
    a4.add(unit, JT, 4.0);  // same 3D area 4 each; 2D areas 1 and 4
    const DistortionMetrics m4 = a4.finish();
    // Normalised σ: total 3D 8, 2D 5 → σ_n = σ·5/8: 4·5/8 = 2.5 and 1·5/8 = 0.625 → max(σ,1/σ) = 2.5, 1.6
    CHECK(m4.areaMax == Approx(2.5).epsilon(1e-14));
    CHECK(m4.areaMean == Approx((2.5 + 1.6) / 2).epsilon(1e-14));
    CHECK(m4.angleMax == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("fold-overs and degenerate samples are counted", "[metrics]") {
    Eigen::Matrix<double, 3, 2> JS;
    JS << 1, 0, 0, 1, 0, 0;
    Eigen::Matrix2d flip;
    flip << -1, 0, 0, 1;
    DistortionAccumulator acc;
    acc.add(JS, Eigen::Matrix2d::Identity(), 1.0);
    acc.add(JS, flip, 1.0);
    acc.add(JS, Eigen::Matrix2d::Zero(), 1.0);
    const DistortionMetrics m = acc.finish();
    CHECK(m.foldovers == 1);
    CHECK(m.degenerate == 1);
    CHECK(std::isinf(m.lInfStretch));
}

TEST_CASE("mesh and continuous metrics agree on a finely tessellated patch", "[metrics]") {
    for (const NurbsSurface& s : {torusPatch(), saddle(), cylinderPatch()}) {
        Model m;
        m.patches.push_back(patchOf(s, "p"));
        const Patch& p = m.patches[0];
        const FitResult fit = fitTextureSurface(p, flattenPatch(p));
        const DistortionMetrics cont = continuousDistortion(p, fit.texture, 8);
        const Tessellation t = tessellateGrid(m, 256);
        std::vector<Eigen::Vector2d> uvs;
        for (const auto& q : t.parameters) uvs.push_back(fit.texture.evaluatePoint(q.x(), q.y()));
        DistortionAccumulator acc;
        accumulateMesh(t.positions, uvs, t.triangles, acc);
        const DistortionMetrics mesh = acc.finish();
        INFO("continuous L2 " << cont.l2Stretch << " mesh " << mesh.l2Stretch << "; area " << cont.areaMean << " / "
                              << mesh.areaMean << "; angle " << cont.angleMean << " / " << mesh.angleMean);
        CHECK(std::abs(mesh.l2Stretch - cont.l2Stretch) < 1e-3);
        CHECK(std::abs(mesh.areaMean - cont.areaMean) < 1e-3);
        CHECK(std::abs(mesh.angleMean - cont.angleMean) < 1e-3);
        CHECK(std::abs(mesh.lInfStretch - cont.lInfStretch) < 1e-2 * cont.lInfStretch);
        CHECK(mesh.area3D == Approx(cont.area3D).epsilon(1e-3));
        CHECK(mesh.foldovers == 0);
    }
}

TEST_CASE("histograms hold the area fractions", "[metrics]") {
    const Patch p = patchOf(torusPatch(), "torus");
    const FitResult fit = fitTextureSurface(p, flattenPatch(p));
    const DistortionMetrics m = continuousDistortion(p, fit.texture);
    double a = 0, b = 0;
    for (double f : m.areaHistogram.fraction) a += f;
    for (double f : m.angleHistogram.fraction) b += f;
    CHECK(a == Approx(1.0).epsilon(1e-12));
    CHECK(b == Approx(1.0).epsilon(1e-12));
    CHECK(m.areaHistogram.edges.front() == 1.0);
}

TEST_CASE("the share within a tolerance, as the threshold's tolerance is stated", "[metrics]") {
    // Half the area: angle distortion Γ/γ = 1.08, no area distortion; the other half: area
    // distortion σ = 1.3 (isotropic). Normalised to the same total area, σ' = σ · 2/2.3.
    const double G = std::sqrt(1.08), s = std::sqrt(1.3);
    Eigen::Matrix<double, 3, 2> A, B;
    A << G, 0, 0, 1 / G, 0, 0;
    B << s, 0, 0, s, 0, 0;
    DistortionAccumulator acc;
    acc.add(A, Eigen::Matrix2d::Identity(), 1.0);
    acc.add(B, Eigen::Matrix2d::Identity(), 1.0 / 1.3);  // surface area 1 each
    const DistortionSummary sum(acc);
    const double k = (1.0 + 1.0 / 1.3) / 2.0;  // texture area over surface area
    // σ' = k (first half), 1.3 k (second half): within 1 + t where max(σ', 1/σ') ≤ 1 + t.
    const double first = std::max(k, 1 / k), second = std::max(1.3 * k, 1 / (1.3 * k));
    INFO("max(σ', 1/σ'): " << first << ", " << second);
    for (double limit : {1.05, 1.1, 1.2, 1.5}) {
        const auto w = sum.within(limit);
        INFO("limit " << limit);
        CHECK(w[0] == Approx(0.5 * (first <= limit) + 0.5 * (second <= limit)).margin(0.01));
        CHECK(w[1] == Approx(limit >= 1.08 ? 1.0 : 0.5).margin(0.01));
    }
}

TEST_CASE("the model-wide summary agrees with merging every sample", "[metrics]") {
    // Three "patches" of affine maps at different scales and stretches, one of them
    // mirrored against its expected orientation: the summary must give the exact
    // stretch, angle, maxima and counts, and the area mean and histogram to within
    // its 1/256-octave bins.
    std::vector<DistortionAccumulator> parts(3);
    DistortionAccumulator all;
    const double scales[3][2] = {{1.0, 1.0}, {2.0, 0.7}, {0.4, 0.45}};
    for (int p = 0; p < 3; ++p)
        for (int k = 0; k < 50; ++k) {
            Eigen::Matrix<double, 3, 2> JS;
            JS << 1, 0.1 * k / 50.0, 0, 1, 0.05, 0;
            Eigen::Matrix2d JT;
            JT << scales[p][0] * (1.0 + 0.01 * k), 0.0, 0.0, scales[p][1];
            const double orientation = p == 2 && k % 10 == 0 ? -1.0 : 1.0;
            parts[p].add(JS, JT, 1.0 + k, orientation);
            all.add(JS, JT, 1.0 + k, orientation);
        }
    DistortionSummary summary;
    for (const auto& a : parts) summary.merge(DistortionSummary(a));
    const DistortionMetrics exact = all.finish(), s = summary.finish();
    CHECK(s.l2Stretch == Approx(exact.l2Stretch).epsilon(1e-12));
    CHECK(s.lInfStretch == Approx(exact.lInfStretch).epsilon(1e-12));
    CHECK(s.angleMean == Approx(exact.angleMean).epsilon(1e-12));
    CHECK(s.angleMax == Approx(exact.angleMax).epsilon(1e-12));
    CHECK(s.areaMax == Approx(exact.areaMax).epsilon(1e-12));
    CHECK(s.areaMean == Approx(exact.areaMean).epsilon(3e-3));
    CHECK(s.foldovers == exact.foldovers);
    CHECK(s.samples == exact.samples);
    CHECK(s.area3D == Approx(exact.area3D).epsilon(1e-12));
    for (std::size_t b = 0; b < s.angleHistogram.fraction.size(); ++b)
        CHECK(s.angleHistogram.fraction[b] == Approx(exact.angleHistogram.fraction[b]).margin(1e-12));
    double moved = 0.0;  // area put in another histogram bin than the exact one
    for (std::size_t b = 0; b < s.areaHistogram.fraction.size(); ++b)
        moved += std::abs(s.areaHistogram.fraction[b] - exact.areaHistogram.fraction[b]);
    CHECK(moved < 0.05);
}

TEST_CASE("a map stretched a million times one way and shrunk as much the other keeps its small singular value",
          "[metrics]") {
    // Γ = 1e6, γ = 1e-6: Γ² + γ² holds γ² below its rounding, so γ must come from Γγ = |S_u × S_v| / |det J_T|.
    Eigen::Matrix<double, 3, 2> JS;
    JS << 1e6, 0, 0, 1e-6, 0, 0;
    DistortionAccumulator acc;
    acc.add(JS, Eigen::Matrix2d::Identity(), 1.0);
    const DistortionMetrics m = acc.finish();
    CHECK(m.angleMax == Approx(1e12).epsilon(1e-12));
    CHECK(m.areaMax == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("the histograms' bins are those of their edges: at them and between them", "[metrics]") {
    Histogram h;
    {
        DistortionAccumulator one;
        Eigen::Matrix<double, 3, 2> JS;
        JS << 1, 0, 0, 1, 0, 0;
        one.add(JS, Eigen::Matrix2d::Identity(), 1.0);
        h = one.finish().angleHistogram;
    }
    REQUIRE(h.fraction.size() == 21);
    // Every edge, a few ulps either side, the middles, below the first, far above, infinity, NaN:
    // the bin a binary search of the edges gives (the last edge at or below, clamped to the bins).
    std::vector<double> xs = {0.0, 0.5, 0.999, 2.5, 1e9, INFINITY, std::nan("")};
    for (std::size_t k = 0; k + 1 < h.edges.size(); ++k) {
        double x = h.edges[k];
        for (int i = 0; i < 3; ++i) x = std::nextafter(x, 0.0);
        for (int i = 0; i < 7; ++i, x = std::nextafter(x, 3.0)) xs.push_back(x);
        xs.push_back(h.edges[k] + 0.025);
    }
    for (double x : xs) {
        INFO(std::hexfloat << x);
        const long search = std::upper_bound(h.edges.begin(), h.edges.end(), x) - h.edges.begin() - 1;
        CHECK(detail::histogramBin(h, x) == std::clamp<long>(search, 0, 20));
    }
}

TEST_CASE("the summary's octave bins are floor(256 log2 x) exactly at and near their ends", "[metrics]") {
    std::vector<double> xs = {1.0, 1e-3, 0.5, 2.0, 7.0, 1e5, 0.999999, 1.000001};
    for (int j = -40; j <= 40; ++j) {
        const double e = std::exp2(j / 256.0);
        double x = e;
        for (int k = 0; k < 3; ++k) x = std::nextafter(x, 0.0);
        for (int k = 0; k < 7; ++k, x = std::nextafter(x, 2.0)) xs.push_back(x);  // e − 3 ulp … e + 3 ulp
        xs.push_back(e * (1.0 + 2e-12));
        xs.push_back(e * (1.0 - 2e-12));
        xs.push_back(std::exp2((j + 0.5) / 256.0));
    }
    for (double x : xs) {
        INFO(std::hexfloat << x);
        CHECK(detail::octaveKey(x) == static_cast<long>(std::floor(256.0 * std::log2(x))));
    }
}
