#pragma once
// Internal: one row of the rational basis R_ij(u,v) = N_i(u) N_j(v) w_ij / Σ N N w
// of a surface, as (control point index, value) pairs — the rows of every
// least-squares system on control points (texture fit, chart adjustment).
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Sparse>

#include "nurbs_atlas/model.h"

namespace nurbs_atlas::detail {

template <int Dim>
void rationalBasisRow(const NurbsSurfaceT<Dim>& s, double u, double v, std::vector<std::pair<int, double>>& row) {
    BasisValues bu, bv;
    evaluateBasis(s.knotsU, s.orderU, s.countU, u, 0, bu);
    evaluateBasis(s.knotsV, s.orderV, s.countV, v, 0, bv);
    const int i0 = bu.span - s.orderU + 1, j0 = bv.span - s.orderV + 1;
    double W = 0.0;
    for (int b = 0; b < s.orderV; ++b)
        for (int a = 0; a < s.orderU; ++a) W += bu.values[0][a] * bv.values[0][b] * s.weight(i0 + a, j0 + b);
    row.clear();
    for (int b = 0; b < s.orderV; ++b)
        for (int a = 0; a < s.orderU; ++a) {
            const double R = bu.values[0][a] * bv.values[0][b] * s.weight(i0 + a, j0 + b) / W;
            if (R != 0.0) row.emplace_back((j0 + b) * s.countU + (i0 + a), R);
        }
}

/// Greville abscissae of one direction, normalised to [0,1].
inline std::vector<double> greville(const std::vector<double>& knots, int order, int count) {
    std::vector<double> g(count);
    const int p = std::max(order - 1, 1);
    for (int i = 0; i < count; ++i) {
        double sum = 0.0;
        for (int k = 1; k <= p; ++k) sum += knots[i + k];
        g[i] = sum / p;
    }
    const double lo = g.front(), span = std::max(g.back() - g.front(), 1e-300);
    for (double& x : g) x = (x - lo) / span;
    return g;
}

/// The smoothness rows of every least-squares system on control points: first
/// differences P_ij − P_i+1,j and P_ij − P_i,j+1, weighted as the Dirichlet
/// energy ∫|∇Δ|² on the Greville grid (sqrt(dual width / spacing)), so that a
/// displacement spreads evenly over the domain in (u,v), not over a few
/// control points where refinement made the spans short.
template <int Dim>
Eigen::SparseMatrix<double> differenceMatrix(const NurbsSurfaceT<Dim>& s) {
    const int cu = s.countU, cv = s.countV;
    const auto gu = greville(s.knotsU, s.orderU, cu), gv = greville(s.knotsV, s.orderV, cv);
    auto dual = [](const std::vector<double>& g, int i) {
        const int n = static_cast<int>(g.size());
        if (n == 1) return 1.0;
        const double a = i > 0 ? g[i] - g[i - 1] : 0.0, b = i + 1 < n ? g[i + 1] - g[i] : 0.0;
        return 0.5 * (a + b);
    };
    const double floor = 1e-9;
    std::vector<Eigen::Triplet<double>> t;
    int r = 0;
    for (int j = 0; j < cv; ++j)
        for (int i = 0; i < cu; ++i) {
            if (i + 1 < cu) {
                const double w = std::sqrt(std::max(dual(gv, j), floor) / std::max(gu[i + 1] - gu[i], floor));
                t.emplace_back(r, j * cu + i, w);
                t.emplace_back(r++, j * cu + i + 1, -w);
            }
            if (j + 1 < cv) {
                const double w = std::sqrt(std::max(dual(gu, i), floor) / std::max(gv[j + 1] - gv[j], floor));
                t.emplace_back(r, j * cu + i, w);
                t.emplace_back(r++, (j + 1) * cu + i, -w);
            }
        }
    Eigen::SparseMatrix<double> D(r, cu * cv);
    D.setFromTriplets(t.begin(), t.end());
    return D;
}

/// Which domain edges of a surface collapse to a point in 3D (poles): u = min,
/// u = max, v = min, v = max — the boundary rows of control points that coincide.
inline std::array<bool, 4> collapsedEdges(const NurbsSurface& s) {
    const double tol = 1e-12 * std::max(controlDiagonal(s), 1e-300);
    auto same = [&](int i0, int j0, int di, int dj, int n) {
        for (int k = 1; k < n; ++k)
            if ((s.point(i0 + k * di, j0 + k * dj) - s.point(i0, j0)).norm() > tol) return false;
        return true;
    };
    return {same(0, 0, 0, 1, s.countV), same(s.countU - 1, 0, 0, 1, s.countV), same(0, 0, 1, 0, s.countU),
            same(0, s.countV - 1, 1, 0, s.countU)};
}

/// Rows P_k − P_k+1 along every collapsed edge of a countU × countV net: a pole
/// must stay a point in texture space, or the map tears open there.
inline Eigen::SparseMatrix<double> tieMatrix(int countU, int countV, const std::array<bool, 4>& collapsed) {
    std::vector<Eigen::Triplet<double>> t;
    int r = 0;
    auto tie = [&](int i0, int j0, int di, int dj, int n) {
        for (int k = 0; k + 1 < n; ++k) {
            t.emplace_back(r, (j0 + k * dj) * countU + i0 + k * di, 1.0);
            t.emplace_back(r++, (j0 + (k + 1) * dj) * countU + i0 + (k + 1) * di, -1.0);
        }
    };
    if (collapsed[0]) tie(0, 0, 0, 1, countV);
    if (collapsed[1]) tie(countU - 1, 0, 0, 1, countV);
    if (collapsed[2]) tie(0, 0, 1, 0, countU);
    if (collapsed[3]) tie(0, countV - 1, 1, 0, countU);
    Eigen::SparseMatrix<double> T(r, countU * countV);
    T.setFromTriplets(t.begin(), t.end());
    return T;
}

/// Whether (u,v) lies on one of the collapsed edges.
template <int Dim>
bool onCollapsedEdge(const NurbsSurfaceT<Dim>& s, const std::array<bool, 4>& collapsed, double u, double v) {
    const auto du = s.domainU(), dv = s.domainV();
    return (collapsed[0] && u <= du[0]) || (collapsed[1] && u >= du[1]) || (collapsed[2] && v <= dv[0]) ||
           (collapsed[3] && v >= dv[1]);
}

}  // namespace nurbs_atlas::detail
