#pragma once
// Internal: a NURBS surface's first derivatives on a tensor grid of parameters, row by row.
//
// Quadratures and checks evaluate one surface (or texture) at every node of a grid u_i × v_j.
// Evaluating node by node repeats the basis functions of each u_i and v_j and the full
// order_u × order_v sum. With the basis kept per row and column, each row first sums the
// homogeneous control points (w P, w) over v — O(count_u · order_v) — and each node then over
// u — O(order_u) — for the point and both derivatives, by the quotient rule.
#include <vector>

#include "nurbs_atlas/nurbs.h"

namespace nurbs_atlas::detail {

/// A B-spline basis at fixed parameters of one direction: per parameter its first control
/// point index, and its `order` values and first derivatives.
struct GridBasis {
    int order = 0;
    std::vector<int> first;
    std::vector<double> value, slope;
};

inline GridBasis gridBasis(const std::vector<double>& knots, int order, int count, const std::vector<double>& x) {
    GridBasis g;
    g.order = order;
    BasisValues b;
    for (double t : x) {
        evaluateBasis(knots, order, count, t, 1, b);
        g.first.push_back(b.span - order + 1);
        for (int a = 0; a < order; ++a) {
            g.value.push_back(b.values[0][a]);
            g.slope.push_back(b.values[1][a]);
        }
    }
    return g;
}

/// Calls f(k, S_u, S_v) at every node k = j · nu + i of the grid bu × bv (bu, bv the basis of
/// `s` at the grid's u and v) with use[k] != 0: the surface's partial derivatives there.
template <int Dim, class F>
void forEachJacobian(const NurbsSurfaceT<Dim>& s, const GridBasis& bu, const GridBasis& bv, const std::vector<char>& use,
                     F&& f) {
    using H = Eigen::Matrix<double, Dim + 1, 1>;  // (w P, w)
    using Vec = typename NurbsSurfaceT<Dim>::Vec;
    const int ku = bu.order, kv = bv.order;
    const int nu = static_cast<int>(bu.first.size()), nv = static_cast<int>(bv.first.size());
    std::vector<H> Q(s.countU), dQ(s.countU);
    for (int j = 0; j < nv; ++j) {
        const std::size_t row = static_cast<std::size_t>(j) * nu;
        bool any = false;
        for (int i = 0; i < nu && !any; ++i) any = use[row + i] != 0;
        if (!any) continue;
        const int j0 = bv.first[j];
        for (int i = 0; i < s.countU; ++i) {
            H q = H::Zero(), dq = H::Zero();
            for (int b = 0; b < kv; ++b) {
                const double w = s.weight(i, j0 + b);
                H h;
                h << w * s.point(i, j0 + b), w;
                q += bv.value[j * kv + b] * h;
                dq += bv.slope[j * kv + b] * h;
            }
            Q[i] = q;
            dQ[i] = dq;
        }
        for (int i = 0; i < nu; ++i) {
            if (!use[row + i]) continue;
            const int i0 = bu.first[i];
            H h = H::Zero(), hu = H::Zero(), hv = H::Zero();
            for (int a = 0; a < ku; ++a) {
                h += bu.value[i * ku + a] * Q[i0 + a];
                hu += bu.slope[i * ku + a] * Q[i0 + a];
                hv += bu.value[i * ku + a] * dQ[i0 + a];
            }
            // S = A / W: S_u = (A_u W − A W_u) / W².
            const double W = h[Dim], w2 = W * W;
            const Vec du = (hu.template head<Dim>() * W - h.template head<Dim>() * hu[Dim]) / w2;
            const Vec dv = (hv.template head<Dim>() * W - h.template head<Dim>() * hv[Dim]) / w2;
            f(row + i, du, dv);
        }
    }
}

}  // namespace nurbs_atlas::detail
