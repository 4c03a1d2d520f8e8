/// \file mesh_refine.cpp
/// Triangles that carry the texture's quality: collapsed triangles removed, and edges
/// inside a patch flipped or split where a triangle's own map into the texture is not
/// the texture's (see tessellate.h).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <unordered_map>

#include "nurbs_atlas/errors.h"
#include "nurbs_atlas/run_context.h"
#include "nurbs_atlas/tessellate.h"

namespace nurbs_atlas {

void dropCollapsed(Tessellation& mesh) {
    if (mesh.positions.empty()) return;
    Eigen::Vector3d lo = mesh.positions[0], hi = lo;
    for (const Eigen::Vector3d& p : mesh.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double d2 = std::pow(1e-9 * std::max((hi - lo).norm(), 1e-300), 2);
    std::size_t keep = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto& T = mesh.triangles[t];
        const Eigen::Vector3d &a = mesh.positions[T[0]], &b = mesh.positions[T[1]], &c = mesh.positions[T[2]];
        if ((a - b).squaredNorm() <= d2 || (b - c).squaredNorm() <= d2 || (c - a).squaredNorm() <= d2) continue;
        mesh.triangles[keep] = T;
        mesh.trianglePatch[keep] = mesh.trianglePatch[t];
        ++keep;
    }
    mesh.triangles.resize(keep);
    mesh.trianglePatch.resize(keep);
}

namespace {

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Whether an edge pair with Gram matrix G collapses: its two edges on one line, to rounding.
bool collapsedPair(double g11, double g12, double g22) {
    return !(g11 * g22 - g12 * g12 > 1e-20 * (g11 + g22) * (g11 + g22));
}

/// Singular values (s1 ≥ s2) of a linear map between planes given by the Gram matrices of
/// two edge pairs, G in the domain and M in the image: the square roots of the eigenvalues
/// of G⁻¹M. False when G is singular (the domain pair collapses).
bool singularValues(double g11, double g12, double g22, double m11, double m12, double m22, double& s1,
                    double& s2) {
    if (collapsedPair(g11, g12, g22)) return false;
    const double detG = g11 * g22 - g12 * g12;
    const double tr = (g22 * m11 - 2.0 * g12 * m12 + g11 * m22) / detG;
    const double det = std::max(m11 * m22 - m12 * m12, 0.0) / detG;
    const double l1 = 0.5 * tr + std::sqrt(std::max(0.25 * tr * tr - det, 0.0));
    s1 = std::sqrt(std::max(l1, 0.0));
    s2 = l1 > 0.0 ? std::sqrt(det / l1) : 0.0;
    return true;
}

using Triangle = std::array<int, 3>;

/// An edge change a round decided on. Triangles t1 = (i, j, k) and, for an edge inside the
/// patch, t2 = (j, i, l); a border edge has t2 = -1.
struct Op {
    enum Kind { Flip, Split, BorderSplit } kind;
    int t1, t2, i, j, k, l;
    Eigen::Vector2d mid = Eigen::Vector2d::Zero();    ///< the new vertex's (u,v) (splits)
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< and its position
    bool across = false;     ///< a border split another patch's split of the same edge asked for
};

/// Where a border node lies on its patch's trim curves: samples of every curve (8 per knot
/// span) and Newton's step from the nearest, so that a border edge can be split on the
/// edge itself rather than on its chord.
class TrimLocator {
public:
    explicit TrimLocator(const Patch& patch) {
        for (const TrimLoop& loop : patch.trims)
            for (const NurbsCurve2& c : loop.curves) {
                const int index = static_cast<int>(curves_.size());
                curves_.push_back(&c);
                const auto d = c.domain();
                std::vector<double> ts;
                for (int k = c.order - 1; k <= c.count(); ++k)
                    if (ts.empty() || c.knots[k] > ts.back()) ts.push_back(c.knots[k]);
                for (std::size_t k = 0; k + 1 < ts.size(); ++k)
                    for (int s = 0; s < 8; ++s) {
                        const double t = ts[k] + (ts[k + 1] - ts[k]) * s / 8.0;
                        samples_.push_back({index, t, c.evaluatePoint(t)});
                    }
                samples_.push_back({index, d[1], c.evaluatePoint(d[1])});
            }
    }
    /// The curve and parameter of the trim point nearest to `uv`; the distance to it.
    double locate(const Eigen::Vector2d& uv, int& curve, double& t) const {
        double best = std::numeric_limits<double>::infinity();
        for (const Sample& s : samples_) {
            const double d = (s.p - uv).squaredNorm();
            if (d < best) {
                best = d;
                curve = s.curve;
                t = s.t;
            }
        }
        if (curves_.empty()) return best;
        const NurbsCurve2& c = *curves_[curve];
        const auto d = c.domain();
        for (int it = 0; it < 6; ++it) {
            const auto [p, dp] = c.evaluate(t);
            const double dd = dp.squaredNorm();
            if (!(dd > 0.0)) break;
            t = std::clamp(t - (p - uv).dot(dp) / dd, d[0], d[1]);
        }
        return (c.evaluatePoint(t) - uv).norm();
    }
    Eigen::Vector2d at(int curve, double t) const { return curves_[curve]->evaluatePoint(t); }

private:
    struct Sample {
        int curve;
        double t;
        Eigen::Vector2d p;
    };
    std::vector<const NurbsCurve2*> curves_;
    std::vector<Sample> samples_;
};

/// One patch's triangles, refined in place; vertices local to the patch.
class PatchRefiner {
public:
    PatchRefiner(const Patch& patch, const TextureSurface& texture, double tolerance)
        : patch_(patch), surface_(patch.surface), texture_(texture), limit_(std::log1p(tolerance)) {}

    std::vector<Eigen::Vector3d> pos;
    std::vector<Eigen::Vector2d> par, uv;
    std::vector<Triangle> tris;
    std::vector<char> busy;  ///< triangles an op of this round changes
    std::vector<Op> ops;

    void start(bool active) {
        bad_.assign(tris.size(), 0.0);
        if (active)
            for (std::size_t t = 0; t < tris.size(); ++t) bad_[t] = badness(tris[t]);
    }

    /// This round's ops: for each bad triangle, worst first, the flip or split of one of its
    /// edges that leaves the triangles it makes least bad, when that is better than now.
    /// `active` false: a patch left as it is (not asked for), whose edges are still known so
    /// that the patches beside it see its borders, and which takes no split from them.
    void propose(bool active) {
        frozen_ = !active;
        edges_.clear();
        for (std::size_t t = 0; t < tris.size(); ++t)
            for (int s = 0; s < 3; ++s) {
                EdgeUse& e = edges_[key(tris[t][s], tris[t][(s + 1) % 3])];
                if (e.count < 2) e.t[e.count] = static_cast<int>(t);
                ++e.count;
            }
        std::vector<int> order;
        for (std::size_t t = 0; t < tris.size(); ++t)
            if (bad_[t] > limit_) order.push_back(static_cast<int>(t));
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return bad_[a] > bad_[b]; });
        busy.assign(tris.size(), 0);
        ops.clear();
        if (frozen_) return;
        for (int t : order) {
            if (busy[t]) continue;
            Op best{};
            double bestBad = std::numeric_limits<double>::infinity();
            // A sliver changes along its longest edge only: its flip joins the middle corner to
            // the corner across (the neighbour split there), or its split. A change of either
            // short edge would lay a new triangle over the neighbour's region in 3D.
            const int only = sliver(pos[tris[t][0]], pos[tris[t][1]], pos[tris[t][2]])
                                 ? (middleCorner(tris[t]) + 1) % 3
                                 : -1;
            for (int s = 0; s < 3; ++s) {
                if (only >= 0 && s != only) continue;
                const int i = tris[t][s], j = tris[t][(s + 1) % 3], k = tris[t][(s + 2) % 3];
                const auto it = edges_.find(key(i, j));
                const Eigen::Vector2d mid = 0.5 * (par[i] + par[j]);
                if (it != edges_.end() && it->second.count == 1) {
                    // A border edge: the driver moves the split onto the edge and to the other
                    // sides, or keeps it alone only on a free edge.
                    const Eigen::Vector3d m = surface_.evaluatePoint(mid.x(), mid.y());
                    const Eigen::Vector2d mu = texture_.evaluatePoint(mid.x(), mid.y());
                    if (!properAt(i, mid, k) || !properAt2(mid, j, k)) continue;
                    const double b = std::max(badnessOf(pos[i], m, pos[k], uv[i], mu, uv[k], {par[i], mid, par[k]}),
                                              badnessOf(m, pos[j], pos[k], mu, uv[j], uv[k], {mid, par[j], par[k]}));
                    if (b < bad_[t] && b < bestBad) {
                        bestBad = b;
                        best = Op{Op::BorderSplit, t, -1, i, j, k, -1, mid, m};
                    }
                    continue;
                }
                if (it == edges_.end() || it->second.count != 2) continue;
                const int other = it->second.t[0] == t ? it->second.t[1] : it->second.t[0];
                int l;
                if (busy[other] || !startAt(tris[other], j, i, l)) continue;
                const double before = std::max(bad_[t], bad_[other]);
                // The flip: (i, l, k) and (l, j, k), when the edge (k, l) is new.
                const Triangle n1{i, l, k}, n2{l, j, k};
                if (k != l && edges_.find(key(k, l)) == edges_.end() && proper(n1) && proper(n2)) {
                    const double b = std::max(badness(n1), badness(n2));
                    if (b < before && b < bestBad) {
                        bestBad = b;
                        best = Op{Op::Flip, t, other, i, j, k, l};
                    }
                }
                // The split at the (u,v) midpoint m: (i, m, k), (m, j, k), (j, m, l), (m, i, l).
                if (properAt(i, mid, k) && properAt2(mid, j, k) && properAt(j, mid, l) && properAt2(mid, i, l)) {
                    const Eigen::Vector3d m = surface_.evaluatePoint(mid.x(), mid.y());
                    const Eigen::Vector2d mu = texture_.evaluatePoint(mid.x(), mid.y());
                    const double b = std::max(
                        std::max(badnessOf(pos[i], m, pos[k], uv[i], mu, uv[k], {par[i], mid, par[k]}),
                                 badnessOf(m, pos[j], pos[k], mu, uv[j], uv[k], {mid, par[j], par[k]})),
                        std::max(badnessOf(pos[j], m, pos[l], uv[j], mu, uv[l], {par[j], mid, par[l]}),
                                 badnessOf(m, pos[i], pos[l], mu, uv[i], uv[l], {mid, par[i], par[l]})));
                    if (b < before && b < bestBad) {
                        bestBad = b;
                        best = Op{Op::Split, t, other, i, j, k, l, mid, m};
                    }
                }
            }
            if (!(bestBad < std::numeric_limits<double>::infinity())) continue;
            ops.push_back(best);
            busy[best.t1] = 1;
            if (best.t2 >= 0) busy[best.t2] = 1;
        }
    }

    /// Where the border edge (a, b) of this patch runs between its two nodes: the (u,v) on its
    /// trim curve at the point nearest to `target` (or halfway along the curve when `target`
    /// is null), for an edge that lies on one trim curve; false otherwise. An untrimmed
    /// patch's border is its domain's, straight in (u,v): the chord's midpoint.
    bool onEdge(int a, int b, const Eigen::Vector3d* target, Eigen::Vector2d& at) {
        if (!patch_.isTrimmed()) {
            at = 0.5 * (par[a] + par[b]);
            return true;
        }
        if (!trims_) trims_ = std::make_unique<TrimLocator>(patch_);
        int ca = -1, cb = -1;
        double ta = 0.0, tb = 0.0;
        const double reach = 1e-6 * (1.0 + par[a].norm() + par[b].norm());
        if (trims_->locate(par[a], ca, ta) > reach || trims_->locate(par[b], cb, tb) > reach || ca != cb) return false;
        if (!target) {
            at = trims_->at(ca, 0.5 * (ta + tb));
            return true;
        }
        // Golden section along the curve between the nodes for the point nearest to the target.
        double lo = std::min(ta, tb), hi = std::max(ta, tb);
        const double g = 0.5 * (std::sqrt(5.0) - 1.0);
        auto dist = [&](double t) {
            const Eigen::Vector2d q = trims_->at(ca, t);
            return (surface_.evaluatePoint(q.x(), q.y()) - *target).squaredNorm();
        };
        double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = dist(x1), f2 = dist(x2);
        for (int it = 0; it < 40; ++it) {
            if (f1 < f2) {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = dist(x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = dist(x2);
            }
        }
        at = trims_->at(ca, 0.5 * (lo + hi));
        return true;
    }

    Eigen::Vector3d surfaceAt(const Eigen::Vector2d& q) const { return surface_.evaluatePoint(q.x(), q.y()); }

    /// Splitting triangle t's border edge (a, b) at `mid` keeps both halves proper in (u,v).
    bool properSplit(int t, int a, int b, const Eigen::Vector2d& mid) const {
        int k;
        return startAt(tris[t], a, b, k) && properAt(a, mid, k) && properAt2(mid, b, k);
    }
    /// ... and t is not taken this round.
    bool canTake(int t, int a, int b, const Eigen::Vector2d& mid) const {
        return !frozen_ && !busy[t] && properSplit(t, a, b, mid);
    }
    void take(int t, int a, int b, const Eigen::Vector2d& mid, const Eigen::Vector3d& point) {
        int k = -1;
        startAt(tris[t], a, b, k);
        busy[t] = 1;
        ops.push_back(Op{Op::BorderSplit, t, -1, a, b, k, -1, mid, point, true});
    }

    /// Applies the round's ops; false when nothing changed.
    bool apply() {
        std::vector<int> changed;
        for (const Op& op : ops) {
            if (op.kind == Op::Flip) {
                // Two flips of one round may not make the same edge.
                if (!edges_.emplace(key(op.k, op.l), EdgeUse{}).second) continue;
                tris[op.t1] = {op.i, op.l, op.k};
                tris[op.t2] = {op.l, op.j, op.k};
                changed.insert(changed.end(), {op.t1, op.t2});
                continue;
            }
            par.push_back(op.mid);
            pos.push_back(op.point);
            uv.push_back(texture_.evaluatePoint(op.mid.x(), op.mid.y()));
            const int m = static_cast<int>(par.size()) - 1;
            tris[op.t1] = {op.i, m, op.k};
            tris.push_back({m, op.j, op.k});
            changed.insert(changed.end(), {op.t1, static_cast<int>(tris.size()) - 1});
            if (op.kind == Op::Split) {
                tris[op.t2] = {op.j, m, op.l};
                tris.push_back({m, op.i, op.l});
                changed.insert(changed.end(), {op.t2, static_cast<int>(tris.size()) - 1});
            }
        }
        if (changed.empty()) return false;
        bad_.resize(tris.size());
        for (int t : changed) bad_[t] = badness(tris[t]);
        return true;
    }

    /// Border edges (a, b) as their triangles walk them, with the triangle.
    template <class F>
    void forBorderEdges(F&& f) const {
        for (const auto& [k, e] : edges_)
            if (e.count == 1) {
                const Triangle& T = tris[e.t[0]];
                for (int s = 0; s < 3; ++s)
                    if (key(T[s], T[(s + 1) % 3]) == k) f(e.t[0], T[s], T[(s + 1) % 3]);
            }
    }

private:
    const Patch& patch_;
    const NurbsSurface& surface_;
    const TextureSurface& texture_;
    std::unique_ptr<TrimLocator> trims_;
    bool frozen_ = false;
    const double limit_;
    std::vector<double> bad_;

    struct EdgeUse {
        int count = 0;
        int t[2] = {-1, -1};
    };
    std::unordered_map<std::uint64_t, EdgeUse> edges_;

    static std::uint64_t key(int a, int b) {
        return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
    }

    /// t's third corner after the edge a → b; false if t does not walk a → b.
    static bool startAt(const Triangle& t, int a, int b, int& third) {
        for (int s = 0; s < 3; ++s)
            if (t[s] == a && t[(s + 1) % 3] == b) {
                third = t[(s + 2) % 3];
                return true;
            }
        return false;
    }

    /// How far a triangle's map into the texture is from the texture's at its centroid:
    /// the largest |log| ratio of singular values, infinite when its UVs turn over or when
    /// its three corners lie on one line in 3D (a sliver); 0 where it cannot be judged (an
    /// edge collapsed to a point, as at a pole, or the texture degenerate there).
    double badnessOf(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                     const Eigen::Vector2d& q0, const Eigen::Vector2d& q1, const Eigen::Vector2d& q2,
                     const std::array<Eigen::Vector2d, 3>& w) const {
        const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
        const Eigen::Vector2d f1 = q1 - q0, f2 = q2 - q0;
        double s1, s2, c1, c2;
        if (!singularValues(e1.dot(e1), e1.dot(e2), e2.dot(e2), f1.dot(f1), f1.dot(f2), f2.dot(f2), s1, s2))
            return sliver(p0, p1, p2) ? std::numeric_limits<double>::infinity() : 0.0;
        const Eigen::Vector2d c = (w[0] + w[1] + w[2]) / 3.0;
        const SurfacePoint S = surface_.evaluate(c.x(), c.y(), 1);
        const SurfacePointT<2> T = texture_.evaluate(c.x(), c.y(), 1);
        if (!singularValues(S.du.dot(S.du), S.du.dot(S.dv), S.dv.dot(S.dv), T.du.dot(T.du), T.du.dot(T.dv),
                            T.dv.dot(T.dv), c1, c2) ||
            !(c2 > 0.0))
            return 0.0;
        if (cross2(f1, f2) * cross2(T.du, T.dv) * cross2(w[1] - w[0], w[2] - w[0]) < 0.0 || !(s2 > 0.0))
            return std::numeric_limits<double>::infinity();
        return std::max(std::abs(std::log(s1 / c1)), std::abs(std::log(s2 / c2)));
    }
    /// Three corners on one line in 3D, none two at one point (that is a pole's edge): a
    /// sliver such as a mesher leaves along a cone's generator, its middle corner on its
    /// longest edge. It covers no surface, yet its UVs (the texture's at three (u,v) that do
    /// not lie on one line) span texels, turned either way, over its neighbours'.
    static bool sliver(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2) {
        const double a = (p1 - p0).squaredNorm(), b = (p2 - p1).squaredNorm(), c = (p0 - p2).squaredNorm();
        return collapsedPair(a, (p1 - p0).dot(p2 - p0), c) && std::min({a, b, c}) > 1e-18 * std::max({a, b, c});
    }
    /// The corner of sliver t that lies between the other two: the corner across its longest edge.
    int middleCorner(const Triangle& t) const {
        int best = 0;
        double longest = -1.0;
        for (int s = 0; s < 3; ++s) {
            const double l = (pos[t[(s + 1) % 3]] - pos[t[(s + 2) % 3]]).squaredNorm();
            if (l > longest) {
                longest = l;
                best = s;
            }
        }
        return best;
    }
    double badness(const Triangle& t) const {
        return badnessOf(pos[t[0]], pos[t[1]], pos[t[2]], uv[t[0]], uv[t[1]], uv[t[2]], {par[t[0]], par[t[1]], par[t[2]]});
    }

    /// (u,v) area positive, relative to the triangle's size.
    static bool properUv(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
        const Eigen::Vector2d x = b - a, y = c - a;
        return cross2(x, y) > 1e-12 * std::max(x.squaredNorm(), y.squaredNorm());
    }
    bool proper(const Triangle& t) const { return properUv(par[t[0]], par[t[1]], par[t[2]]); }
    bool properAt(int a, const Eigen::Vector2d& m, int c) const { return properUv(par[a], m, par[c]); }
    bool properAt2(const Eigen::Vector2d& m, int b, int c) const { return properUv(m, par[b], par[c]); }
};

/// The round's border splits settled across patches: one with welded other sides moved onto
/// the edge and given to them (all or none), one without kept only on a free edge.
/// `lo` and `near`: the mesh's lowest corner and the distance within which borders may be
/// one edge of the model.
void settleBorderSplits(std::vector<PatchRefiner>& refiners, const Model& model, const Eigen::Vector3d& lo,
                        double near) {
    const int n = static_cast<int>(refiners.size());
    // Border edges that are one edge of the model end at the same welded points: the
    // CAD mesh's faces on an edge, and both sides of a closed face's seam.
    using PointKey = std::array<double, 6>;
    auto edgeKey = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        const bool swap = std::lexicographical_compare(b.data(), b.data() + 3, a.data(), a.data() + 3);
        const Eigen::Vector3d& x = swap ? b : a;
        const Eigen::Vector3d& y = swap ? a : b;
        return PointKey{x.x(), x.y(), x.z(), y.x(), y.y(), y.z()};
    };
    struct Side {
        int patch, tri, a, b;
    };
    std::map<PointKey, std::vector<Side>> sides;
    // Border edges on a grid of cells 2 `near` wide: an edge with no welded other side may
    // still run along another border (welded nowhere, or at other nodes); split alone it
    // would open a crack there and push its UVs into the other side's. It is split
    // alone only where no other border comes near it (a free edge).
    struct Segment {
        int patch, a, b;
    };
    std::vector<Segment> segments;
    std::unordered_map<std::uint64_t, std::vector<int>> grid;
    auto cellOf = [&](const Eigen::Vector3d& x) {
        const Eigen::Vector3d c = ((x - lo) / (2.0 * near)).array().floor();
        return std::array<std::int64_t, 3>{static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()),
                                           static_cast<std::int64_t>(c.z())};
    };
    auto cellKey = [](const std::array<std::int64_t, 3>& c) {
        return (static_cast<std::uint64_t>(c[0] & 0x1fffff) << 42) |
               (static_cast<std::uint64_t>(c[1] & 0x1fffff) << 21) | static_cast<std::uint64_t>(c[2] & 0x1fffff);
    };
    for (int p = 0; p < n; ++p)
        refiners[p].forBorderEdges([&](int t, int a, int b) {
            sides[edgeKey(refiners[p].pos[a], refiners[p].pos[b])].push_back({p, t, a, b});
            const int id = static_cast<int>(segments.size());
            segments.push_back({p, a, b});
            // The cells of its points `near` apart: a point within `near` of the segment
            // is within 1.5 `near` of one of them, so in a cell next to that one's.
            const Eigen::Vector3d &pa = refiners[p].pos[a], &pb = refiners[p].pos[b];
            const int steps = 1 + static_cast<int>((pb - pa).norm() / near);
            std::vector<std::uint64_t> cells;
            for (int k = 0; k <= steps; ++k)
                cells.push_back(cellKey(cellOf(pa + (pb - pa) * (static_cast<double>(k) / steps))));
            std::sort(cells.begin(), cells.end());
            cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
            for (std::uint64_t c : cells) grid[c].push_back(id);
        });
    // Another border than (p's edge a–b and its neighbours at a and b) within `near` of x.
    auto otherBorderNear = [&](int p, int a, int b, const Eigen::Vector3d& x) {
        const auto c = cellOf(x);
        std::vector<int> ids;
        for (std::int64_t dx = -1; dx <= 1; ++dx)
            for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dz = -1; dz <= 1; ++dz) {
                    const auto it = grid.find(cellKey({c[0] + dx, c[1] + dy, c[2] + dz}));
                    if (it != grid.end()) ids.insert(ids.end(), it->second.begin(), it->second.end());
                }
        for (int id : ids) {
            const Segment& s = segments[id];
            if (s.patch == p && (s.a == a || s.b == a || s.a == b || s.b == b)) continue;
            const Eigen::Vector3d &u = refiners[s.patch].pos[s.a], &w = refiners[s.patch].pos[s.b];
            const Eigen::Vector3d d = w - u;
            const double dd = d.squaredNorm();
            const double f = dd > 0.0 ? std::clamp((x - u).dot(d) / dd, 0.0, 1.0) : 0.0;
            if ((u + f * d - x).norm() <= near) return true;
        }
        return false;
    };
    // In patch order, each border split with other sides is moved onto the edge itself
    // (halfway along this side's trim curve, the nearest point of each other side's),
    // all sides at one point; it is given up where a side cannot take it this round.
    for (int p = 0; p < n; ++p) {
        PatchRefiner& r = refiners[p];
        for (std::size_t o = 0, own = r.ops.size(); o < own; ++o) {
            const Op op = r.ops[o];  // a copy: the other side may be this patch, whose ops grow
            if (op.kind != Op::BorderSplit || op.across) continue;
            std::vector<Side> across;
            for (const Side& s : sides[edgeKey(r.pos[op.i], r.pos[op.j])])
                if (!(s.patch == p && s.tri == op.t1)) across.push_back(s);
            bool ok = true;
            Eigen::Vector2d mid = op.mid;
            Eigen::Vector3d point = op.point;
            std::vector<Eigen::Vector2d> at(across.size());
            if (across.empty()) {
                // Where the model's topology is known, only a patch with an edge no other
                // patch shares has free borders at all.
                ok = (!model.topologyKnown || model.patches[p].freeEdges) &&
                     !otherBorderNear(p, op.i, op.j, r.pos[op.i]) && !otherBorderNear(p, op.i, op.j, r.pos[op.j]) &&
                     !otherBorderNear(p, op.i, op.j, op.point);
            } else {
                // Each side's point between its nodes (not round a closed curve the other way).
                auto between = [](const PatchRefiner& q, int a, int b, const Eigen::Vector2d& m) {
                    const Eigen::Vector3d x = q.surfaceAt(m);
                    return (m - 0.5 * (q.par[a] + q.par[b])).norm() <= 0.5 * (q.par[a] - q.par[b]).norm() &&
                           (x - 0.5 * (q.pos[a] + q.pos[b])).norm() <= 0.5 * (q.pos[a] - q.pos[b]).norm();
                };
                ok = r.onEdge(op.i, op.j, nullptr, mid) && between(r, op.i, op.j, mid) &&
                     r.properSplit(op.t1, op.i, op.j, mid);
                if (ok) point = r.surfaceAt(mid);
                for (std::size_t k = 0; ok && k < across.size(); ++k) {
                    PatchRefiner& q = refiners[across[k].patch];
                    ok = q.onEdge(across[k].a, across[k].b, &point, at[k]) &&
                         between(q, across[k].a, across[k].b, at[k]) &&
                         (q.surfaceAt(at[k]) - point).norm() <= near &&
                         q.canTake(across[k].tri, across[k].a, across[k].b, at[k]);
                }
            }
            if (!ok) {
                r.ops[o].t2 = -2;  // given up: its triangle is free for a split from across
                r.busy[op.t1] = 0;
                continue;
            }
            r.ops[o].mid = mid;
            r.ops[o].point = point;
            for (std::size_t k = 0; k < across.size(); ++k)
                refiners[across[k].patch].take(across[k].tri, across[k].a, across[k].b, at[k], point);
        }
    }
    for (PatchRefiner& r : refiners)
        r.ops.erase(std::remove_if(r.ops.begin(), r.ops.end(), [](const Op& op) { return op.t2 == -2; }),
                    r.ops.end());
}

}  // namespace

int refineForTexture(Tessellation& mesh, const Model& model, const std::vector<TextureSurface>& textures,
                     const TextureRefineOptions& options) {
    const int n = static_cast<int>(model.patches.size());
    if (static_cast<int>(textures.size()) != n)
        throw InvalidInput({Problem{-1, {}, "textures", "one texture per patch (" + std::to_string(n) + ")",
                                    std::to_string(textures.size())}});
    std::vector<char> selected(n, options.patches.empty() ? 1 : 0);
    for (int p : options.patches)
        if (p >= 0 && p < n) selected[p] = 1;
    std::vector<std::vector<int>> patchTriangles(n);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const int p = mesh.trianglePatch[t];
        if (p < 0 || p >= n)
            throw InvalidInput({Problem{-1, {}, "triangle_patch[" + std::to_string(t) + "]",
                                        "a patch index in [0, " + std::to_string(n) + ")", std::to_string(p)}});
        patchTriangles[p].push_back(static_cast<int>(t));
    }
    // Each patch on its own vertices: `global[p][v]` is local vertex v's index in the mesh.
    std::vector<PatchRefiner> refiners;
    refiners.reserve(n);
    for (int p = 0; p < n; ++p) refiners.emplace_back(model.patches[p], textures[p], options.tolerance);
    std::vector<std::vector<int>> global(n);
    parallelFor(n, options.threads, nullptr, [&](int p) {
        PatchRefiner& r = refiners[p];
        std::unordered_map<int, int> local;
        for (int t : patchTriangles[p]) {
            Triangle tri;
            for (int c = 0; c < 3; ++c) {
                const int v = mesh.triangles[t][c];
                auto [it, fresh] = local.emplace(v, static_cast<int>(global[p].size()));
                if (fresh) {
                    global[p].push_back(v);
                    r.par.push_back(mesh.parameters[v]);
                    r.pos.push_back(mesh.positions[v]);
                    r.uv.push_back(textures[p].evaluatePoint(mesh.parameters[v].x(), mesh.parameters[v].y()));
                }
                tri[c] = it->second;
            }
            r.tris.push_back(tri);
        }
        r.start(selected[p]);
    });
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
    for (const Eigen::Vector3d& x : mesh.positions) {
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
    }
    // Borders nearer than this may be one edge of the model: a few times the distance at
    // which the CAD mesh welds its faces' nodes, which is also its chords' deviation from
    // the surface (one side's chord passes that far from the other side's node on the edge).
    const double near = mesh.positions.empty() ? 1.0 : std::max(4e-3 * (hi - lo).norm(), 1e-300);
    bool anyChange = false;
    for (int round = 0; round < options.rounds; ++round) {
        parallelFor(n, options.threads, nullptr, [&](int p) { refiners[p].propose(selected[p]); });
        bool border = false;
        for (const PatchRefiner& r : refiners)
            for (const Op& op : r.ops) border = border || op.kind == Op::BorderSplit;
        if (border) settleBorderSplits(refiners, model, lo, near);
        std::vector<char> changed(n, 0);
        parallelFor(n, options.threads, nullptr, [&](int p) { changed[p] = refiners[p].apply(); });
        if (std::find(changed.begin(), changed.end(), 1) == changed.end()) break;
        anyChange = true;
    }
    if (!anyChange) return 0;
    std::vector<Triangle> triangles;
    std::vector<int> trianglePatch;
    triangles.reserve(mesh.triangles.size());
    trianglePatch.reserve(mesh.triangles.size());
    int added = 0;
    for (int p = 0; p < n; ++p) {
        const PatchRefiner& r = refiners[p];
        const int known = static_cast<int>(global[p].size());
        const int base = static_cast<int>(mesh.positions.size());
        for (std::size_t v = known; v < r.pos.size(); ++v) {
            mesh.positions.push_back(r.pos[v]);
            mesh.parameters.push_back(r.par[v]);
            mesh.vertexPatch.push_back(p);
        }
        added += static_cast<int>(r.pos.size()) - known;
        for (Triangle t : r.tris) {
            for (int& v : t) v = v < known ? global[p][v] : base + (v - known);
            triangles.push_back(t);
            trianglePatch.push_back(p);
        }
    }
    mesh.triangles = std::move(triangles);
    mesh.trianglePatch = std::move(trianglePatch);
    return added;
}

}  // namespace nurbs_atlas
