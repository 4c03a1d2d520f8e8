#include "nurbs_atlas/io_blender.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "format.h"

namespace nurbs_atlas {

using detail::num;

std::vector<double> blenderKnotVector(int n, int order, bool cyclic, bool endpoint, bool bezier) {
    const int repeatInner = bezier ? order - 1 : 1;
    const int head = endpoint ? (order - (cyclic ? 1 : 0)) : (bezier ? std::min(2, repeatInner) : 1);
    const int tail = cyclic ? 2 * order - 1 : (endpoint ? order : 0);
    const int count = n + order + (cyclic ? order - 1 : 0);
    std::vector<double> k(static_cast<std::size_t>(std::max(count, 0)), 0.0);
    if (count - tail < 0) return k;
    int r = head;
    double cur = 0.0;
    const int off = (endpoint && cyclic) ? 1 : 0;
    if (off) {
        k[0] = 0.0;
        cur = 1.0;
    }
    for (int i = off; i < count - tail; ++i) {
        k[i] = cur;
        if (--r == 0) {
            cur += 1.0;
            r = repeatInner;
        }
    }
    for (int i = 0; i < tail; ++i) k[count - tail + i] = cur + (k[i] - k[0]);
    return k;
}

std::string blenderDirectionProblem(int n, int order, bool cyclic, bool endpoint, bool bezier) {
    if (order < 2) return "order >= 2, found " + std::to_string(order);
    if (order > kMaxOrder)
        return "order <= " + std::to_string(kMaxOrder) + ", found " + std::to_string(order);
    if (n < 2) return "at least 2 points, found " + std::to_string(n);
    if (n < order)
        return "at least order = " + std::to_string(order) + " points, found " + std::to_string(n);
    if (bezier && cyclic && n % (order - 1) != 0)
        return "a point count divisible by order-1 = " + std::to_string(order - 1) +
               " for cyclic Bezier knots, found " + std::to_string(n);
    if (bezier && !cyclic && !endpoint && n <= order)
        return "more than order = " + std::to_string(order) + " points for Bezier knots, found " +
               std::to_string(n);
    return {};
}

NurbsSurface surfaceFromBlender(const BlenderSpline& sp, const std::string& name) {
    std::vector<Problem> problems;
    auto direction = [&](int n, int order, bool cyclic, bool endpoint, bool bezier, const char* d) {
        const std::string why = blenderDirectionProblem(n, order, cyclic, endpoint, bezier);
        if (!why.empty()) {
            const auto at = why.find(", found ");
            problems.push_back(Problem{-1, name, std::string("points/order ") + d, why.substr(0, at),
                                       at == std::string::npos ? std::string() : why.substr(at + 8)});
        }
    };
    direction(sp.countU, sp.orderU, sp.cyclicU, sp.endpointU, sp.bezierU, "u");
    direction(sp.countV, sp.orderV, sp.cyclicV, sp.endpointV, sp.bezierV, "v");
    const std::size_t n = static_cast<std::size_t>(std::max(sp.countU, 0)) * std::max(sp.countV, 0);
    if (problems.empty() && sp.points.size() != n)
        problems.push_back(Problem{-1, name, "points", std::to_string(n) + " points (u " +
                                                            std::to_string(sp.countU) + " x v " +
                                                            std::to_string(sp.countV) + ")",
                                   std::to_string(sp.points.size())});
    if (problems.empty()) {
        for (std::size_t k = 0; k < n; ++k) {
            const Eigen::Vector4d& p = sp.points[k];
            const std::string where = "points[" + std::to_string(k) + "] (u " +
                                      std::to_string(k % sp.countU) + ", v " +
                                      std::to_string(k / sp.countU) + ")";
            if (!p.head<3>().allFinite()) {
                std::ostringstream f;
                f << p.head<3>().transpose();
                problems.push_back(Problem{-1, name, where + ".co", "finite coordinates", f.str()});
            } else if (!(p.w() > 0.0) || !std::isfinite(p.w())) {
                problems.push_back(Problem{-1, name, where + ".weight", "a finite weight > 0", num(p.w())});
            }
            if (problems.size() >= 8) break;  // enough to show what is wrong
        }
    }
    if (!problems.empty()) throw InvalidInput(std::move(problems));

    NurbsSurface s;
    s.orderU = sp.orderU;
    s.orderV = sp.orderV;
    s.countU = sp.cyclicU ? sp.countU + sp.orderU - 1 : sp.countU;
    s.countV = sp.cyclicV ? sp.countV + sp.orderV - 1 : sp.countV;
    s.knotsU = blenderKnotVector(sp.countU, sp.orderU, sp.cyclicU, sp.endpointU, sp.bezierU);
    s.knotsV = blenderKnotVector(sp.countV, sp.orderV, sp.cyclicV, sp.endpointV, sp.bezierV);
    s.points.resize(static_cast<std::size_t>(s.countU) * s.countV);
    s.weights.resize(s.points.size());
    bool rational = false;
    for (int j = 0; j < s.countV; ++j)
        for (int i = 0; i < s.countU; ++i) {
            const Eigen::Vector4d& p = sp.points[(j % sp.countV) * sp.countU + (i % sp.countU)];
            s.points[j * s.countU + i] = p.head<3>();
            s.weights[j * s.countU + i] = p.w();
            rational = rational || p.w() != sp.points[0].w();
        }
    if (!rational) s.weights.clear();  // all equal weights cancel out
    return s;
}

std::vector<double> blenderTessellationParameters(int count, int order, bool cyclic, bool endpoint,
                                                  bool bezier, int resolution) {
    const std::vector<double> k = blenderKnotVector(count, order, cyclic, endpoint, bezier);
    const double t0 = k[order - 1];
    const double t1 = cyclic ? k[count + order - 1] : k[count];
    const int N = count * std::max(resolution, 1);
    std::vector<double> t(static_cast<std::size_t>(N));
    const double step = (t1 - t0) / (cyclic ? N : std::max(N - 1, 1));
    for (int i = 0; i < N; ++i) t[i] = t0 + step * i;
    return t;
}

}  // namespace nurbs_atlas
