#include "polygon.h"

#include <algorithm>
#include <cmath>

namespace nurbs_atlas::detail {

double signedArea(const Loop2& loop) {
    double a = 0.0;
    const std::size_t n = loop.size();
    for (std::size_t i = 0; i < n; ++i) {
        const auto& p = loop[i];
        const auto& q = loop[(i + 1) % n];
        a += p.x() * q.y() - q.x() * p.y();
    }
    return 0.5 * a;
}

double regionArea(const Region2& region) {
    double a = 0.0;
    for (const auto& l : region) a += signedArea(l);
    return a;
}

Box2 regionBox(const Region2& region) {
    Box2 b;
    for (const auto& l : region)
        for (const auto& p : l) b.add(p);
    return b;
}

bool insideRegion(const Region2& region, const Eigen::Vector2d& p) {
    bool in = false;
    for (const auto& l : region) {
        const std::size_t n = l.size();
        for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
            const auto& a = l[i];
            const auto& b = l[j];
            if ((a.y() > p.y()) != (b.y() > p.y())) {
                const double x = a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
                if (p.x() < x) in = !in;
            }
        }
    }
    return in;
}

namespace {

struct Edge {
    Eigen::Vector2d a, b;
    Box2 box;
};

std::vector<Edge> edgesOf(const Region2& r) {
    std::vector<Edge> e;
    for (const auto& l : r) {
        const std::size_t n = l.size();
        for (std::size_t i = 0; i < n; ++i) {
            Edge x{l[i], l[(i + 1) % n], {}};
            x.box.add(x.a);
            x.box.add(x.b);
            e.push_back(x);
        }
    }
    return e;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d d = b - a;
    const double dd = d.squaredNorm();
    const double t = dd > 0.0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
    return (a + t * d - p).norm();
}

// Σ over the parts of `from`'s edges that lie inside `in` of the shoelace term
// (times `sign`, the orientation of `from`). Parts within `eps` of in's boundary
// are shared boundary: counted once (by the `countShared` side) where both run
// the same way, and not at all where they run opposite ways (two regions that
// touch along a seam).
double boundaryInside(const std::vector<Edge>& from, double sign, const std::vector<Edge>& inEdges, double inSign,
                      const Region2& in, const Box2& inBox, double eps, bool countShared) {
    double sum = 0.0;
    std::vector<double> cuts;
    Box2 grown = inBox;
    grown.lo.array() -= eps;
    grown.hi.array() += eps;
    for (const Edge& e : from) {
        if (!e.box.overlaps(grown)) continue;  // entirely outside
        cuts.assign({0.0, 1.0});
        const Eigen::Vector2d d = e.b - e.a;
        for (const Edge& f : inEdges) {
            if (!e.box.overlaps(f.box)) continue;
            const Eigen::Vector2d g = f.b - f.a;
            const double den = cross(d, g);
            if (den == 0.0) continue;  // parallel: no crossing point
            const Eigen::Vector2d w = f.a - e.a;
            const double s = cross(w, g) / den, t = cross(w, d) / den;
            if (s > 0.0 && s < 1.0 && t >= 0.0 && t <= 1.0) cuts.push_back(s);
        }
        std::sort(cuts.begin(), cuts.end());
        for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
            if (cuts[k + 1] <= cuts[k]) continue;
            const Eigen::Vector2d p = e.a + cuts[k] * d, q = e.a + cuts[k + 1] * d, m = 0.5 * (p + q);
            double best = eps;
            const Edge* near = nullptr;
            for (const Edge& f : inEdges) {
                if (m.x() < f.box.lo.x() - eps || m.x() > f.box.hi.x() + eps || m.y() < f.box.lo.y() - eps ||
                    m.y() > f.box.hi.y() + eps)
                    continue;
                const double dist = segmentDistance(m, f.a, f.b);
                if (dist <= best) {
                    best = dist;
                    near = &f;
                }
            }
            bool count;
            if (near) count = countShared && sign * inSign * d.dot(near->b - near->a) > 0.0;
            else count = insideRegion(in, m);
            if (count) sum += 0.5 * sign * cross(p, q);
        }
    }
    return sum;
}

}  // namespace

double intersectionArea(const Region2& a, const Region2& b, double eps) {
    Box2 ba = regionBox(a), bb = regionBox(b);
    if (ba.empty() || bb.empty()) return 0.0;
    Box2 ga = ba;
    ga.lo.array() -= eps;
    ga.hi.array() += eps;
    if (!ga.overlaps(bb)) return 0.0;
    // Green's theorem wants both regions counter-clockwise (a mirrored patch's outline is not).
    const double sa = regionArea(a) < 0.0 ? -1.0 : 1.0, sb = regionArea(b) < 0.0 ? -1.0 : 1.0;
    const auto ea = edgesOf(a), eb = edgesOf(b);
    return std::max(0.0, boundaryInside(ea, sa, eb, sb, b, bb, eps, true) +
                             boundaryInside(eb, sb, ea, sa, a, ba, eps, false));
}

}  // namespace nurbs_atlas::detail
