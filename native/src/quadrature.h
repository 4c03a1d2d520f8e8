#pragma once
// Internal: Gauss–Legendre quadrature on [0,1] and the distinct knots of a domain.
#include <algorithm>
#include <cmath>
#include <vector>

namespace nurbs_atlas::detail {

inline void gaussLegendre(int n, std::vector<double>& x, std::vector<double>& w) {
    x.resize(n);
    w.resize(n);
    for (int i = 0; i < n; ++i) {
        double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = 0.0;
            for (int k = 0; k < n; ++k) {
                const double p2 = p1;
                p1 = p0;
                p0 = ((2.0 * k + 1.0) * z * p1 - k * p2) / (k + 1.0);
            }
            dp = n * (z * p0 - p1) / (z * z - 1.0);
            const double dz = p0 / dp;
            z -= dz;
            if (std::abs(dz) < 1e-15) break;
        }
        x[i] = 0.5 * (1.0 - z);
        w[i] = 1.0 / ((1.0 - z * z) * dp * dp);  // 2/((1-z²)P'²) on [-1,1], halved for [0,1]
    }
}

inline std::vector<double> distinctKnots(const std::vector<double>& k, int order, int count) {
    std::vector<double> out;
    for (int i = order - 1; i <= count; ++i)
        if (out.empty() || k[i] > out.back()) out.push_back(k[i]);
    return out;
}

/// The cells of the continuous quadrature along one direction (accumulateContinuous):
/// `cellsPerSpan` per knot span, at least 32 in all; their edges, in order.
inline std::vector<double> cellEdges(const std::vector<double>& knots, int order, int count, int cellsPerSpan) {
    const auto ks = distinctKnots(knots, order, count);
    const int spans = static_cast<int>(ks.size()) - 1;
    const int per = std::max(cellsPerSpan, (32 + spans - 1) / spans);
    std::vector<double> edges;
    for (int a = 0; a < spans; ++a)
        for (int i = 0; i < per; ++i) edges.push_back(ks[a] + (ks[a + 1] - ks[a]) * i / per);
    edges.push_back(ks.back());
    return edges;
}

/// The quadrature's nodes along one direction: `x` (the Gauss–Legendre points on [0,1]) in
/// every cell of `edges`, in order.
inline std::vector<double> cellNodes(const std::vector<double>& edges, const std::vector<double>& x) {
    std::vector<double> out;
    for (std::size_t a = 0; a + 1 < edges.size(); ++a)
        for (double t : x) out.push_back(edges[a] + (edges[a + 1] - edges[a]) * t);
    return out;
}

}  // namespace nurbs_atlas::detail
