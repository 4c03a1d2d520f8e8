#include "polygon.h"

#include <algorithm>
#include <array>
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

namespace {

/// Whether edge a–b crosses the ray from p towards +x (the even-odd test's step).
bool crossesRay(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    if ((a.y() > p.y()) == (b.y() > p.y())) return false;
    return p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
}

}  // namespace

bool insideRegion(const Region2& region, const Eigen::Vector2d& p) {
    bool in = false;
    for (const auto& l : region) {
        const std::size_t n = l.size();
        for (std::size_t i = 0, j = n - 1; i < n; j = i++)
            if (crossesRay(l[i], l[j], p)) in = !in;
    }
    return in;
}

namespace {

struct Edge {
    Eigen::Vector2d a, b;
    Box2 box;
};

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d d = b - a;
    const double dd = d.squaredNorm();
    const double t = dd > 0.0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
    return (a + t * d - p).norm();
}

/// A region's edges in a uniform grid over its box grown by `eps`, so that the edges near
/// a segment or a point, and those crossing a horizontal line, are found without visiting
/// all of them: two outlines of a few hundred vertices each otherwise cost every pair of
/// their edges. Candidates come back in edge order, so every sum and every choice among
/// equals is the one a walk over all edges makes.
class EdgeGrid {
public:
    EdgeGrid(const Region2& r, double eps) {
        for (const auto& l : r) {
            const std::size_t n = l.size();
            for (std::size_t i = 0; i < n; ++i) {
                Edge x{l[i], l[(i + 1) % n], {}};
                x.box.add(x.a);
                x.box.add(x.b);
                edges.push_back(x);
                box.add(x.a);
            }
        }
        box.lo.array() -= eps;
        box.hi.array() += eps;
        const double side = std::ceil(std::sqrt(static_cast<double>(edges.size()) / 2.0));
        nx_ = ny_ = static_cast<int>(std::clamp(side, 1.0, 256.0));
        const Eigen::Vector2d ext = (box.hi - box.lo).cwiseMax(1e-300);
        scale_ = Eigen::Vector2d(nx_ / ext.x(), ny_ / ext.y());
        cells_.resize(static_cast<std::size_t>(nx_) * ny_);
        rows_.resize(ny_);
        stamp_.assign(edges.size(), 0);
        for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
            const auto [x0, y0, x1, y1] = span(edges[e].box, 0.0);
            for (int y = y0; y <= y1; ++y) {
                rows_[y].push_back(e);
                for (int x = x0; x <= x1; ++x) cells_[static_cast<std::size_t>(y) * nx_ + x].push_back(e);
            }
        }
    }

    /// Indices of the edges whose cells meet `b` grown by `eps`, ascending.
    const std::vector<int>& near(const Box2& b, double eps) {
        found_.clear();
        ++visit_;
        const auto [x0, y0, x1, y1] = span(b, eps);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                for (int e : cells_[static_cast<std::size_t>(y) * nx_ + x])
                    if (stamp_[e] != visit_) {
                        stamp_[e] = visit_;
                        found_.push_back(e);
                    }
        std::sort(found_.begin(), found_.end());
        return found_;
    }

    /// Even-odd: whether p is inside the region (insideRegion's test on the edges of p's row).
    bool inside(const Eigen::Vector2d& p) const {
        if (p.y() < box.lo.y() || p.y() > box.hi.y()) return false;
        const int y = std::clamp(static_cast<int>((p.y() - box.lo.y()) * scale_.y()), 0, ny_ - 1);
        bool in = false;
        // insideRegion walks each loop's edges from a vertex to the one before it.
        for (int e : rows_[y])
            if (crossesRay(edges[e].b, edges[e].a, p)) in = !in;
        return in;
    }

    std::vector<Edge> edges;
    Box2 box;  ///< of the region, grown by eps

private:
    std::array<int, 4> span(const Box2& b, double eps) const {
        auto cell = [](double t, int n) { return std::clamp(static_cast<int>(std::floor(t)), 0, n - 1); };
        return {cell((b.lo.x() - eps - box.lo.x()) * scale_.x(), nx_), cell((b.lo.y() - eps - box.lo.y()) * scale_.y(), ny_),
                cell((b.hi.x() + eps - box.lo.x()) * scale_.x(), nx_), cell((b.hi.y() + eps - box.lo.y()) * scale_.y(), ny_)};
    }

    int nx_ = 1, ny_ = 1;
    Eigen::Vector2d scale_;
    std::vector<std::vector<int>> cells_, rows_;
    std::vector<unsigned> stamp_;
    unsigned visit_ = 0;
    std::vector<int> found_;
};

// Σ over the parts of `from`'s edges that lie inside `in` of the shoelace term
// (times `sign`, the orientation of `from`). Parts within `eps` of in's boundary
// are shared boundary: counted once (by the `countShared` side) where both run
// the same way, and not at all where they run opposite ways (two regions that
// touch along a seam).
double boundaryInside(const std::vector<Edge>& from, double sign, EdgeGrid& in, double inSign, double eps,
                      bool countShared) {
    double sum = 0.0;
    std::vector<double> cuts;
    const std::vector<Edge>& inEdges = in.edges;
    for (const Edge& e : from) {
        if (!e.box.overlaps(in.box)) continue;  // entirely outside
        cuts.assign({0.0, 1.0});
        const Eigen::Vector2d d = e.b - e.a;
        for (int fi : in.near(e.box, 0.0)) {
            const Edge& f = inEdges[fi];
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
            const Edge* close = nullptr;
            Box2 at;
            at.add(m);
            for (int fi : in.near(at, eps)) {
                const Edge& f = inEdges[fi];
                if (m.x() < f.box.lo.x() - eps || m.x() > f.box.hi.x() + eps || m.y() < f.box.lo.y() - eps ||
                    m.y() > f.box.hi.y() + eps)
                    continue;
                const double dist = segmentDistance(m, f.a, f.b);
                if (dist <= best) {
                    best = dist;
                    close = &f;
                }
            }
            bool count;
            if (close) count = countShared && sign * inSign * d.dot(close->b - close->a) > 0.0;
            else count = in.inside(m);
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
    EdgeGrid ea(a, eps), eb(b, eps);
    return std::max(0.0, boundaryInside(ea.edges, sa, eb, sb, eps, true) + boundaryInside(eb.edges, sb, ea, sa, eps, false));
}

}  // namespace nurbs_atlas::detail
