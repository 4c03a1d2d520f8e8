#include "nurbs_atlas/seams.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "polygon.h"
#include "union_find.h"

namespace nurbs_atlas {

namespace {

NurbsCurve2 line(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    NurbsCurve2 c;
    c.order = 2;
    c.knots = {0.0, 0.0, 1.0, 1.0};
    c.points = {a, b};
    return c;
}

std::vector<double> distinctInside(const std::vector<double>& knots, double lo, double hi) {
    std::vector<double> out;
    for (double k : knots)
        if (k > lo && k < hi && (out.empty() || k > out.back())) out.push_back(k);
    return out;
}

/// Unit S_u × S_v at uv; where the surface is singular (a pole), just inside towards the domain centre.
Eigen::Vector3d robustNormal(const NurbsSurface& s, Eigen::Vector2d uv) {
    const auto du = s.domainU(), dv = s.domainV();
    const Eigen::Vector2d centre(0.5 * (du[0] + du[1]), 0.5 * (dv[0] + dv[1]));
    for (int k = 0; k < 6; ++k) {
        const SurfacePoint p = s.evaluate(uv.x(), uv.y(), 1);
        const Eigen::Vector3d n = p.du.cross(p.dv);
        const double scale = p.du.norm() * p.dv.norm();
        if (n.norm() > 1e-8 * scale && scale > 0.0) return n.normalized();
        uv += 1e-3 * std::pow(4.0, k) * (centre - uv);
    }
    return Eigen::Vector3d::Zero();
}

struct Sampler {
    const NurbsSurface& s;
    double tol;
    int maxDepth;
    Eigen::Vector3d at(const NurbsCurve2& c, double t) const {
        const Eigen::Vector2d uv = c.evaluatePoint(t);
        return s.evaluatePoint(uv.x(), uv.y());
    }
    void refine(const NurbsCurve2& c, double t0, double t1, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                int depth, std::vector<double>& out) const {
        const double tm = 0.5 * (t0 + t1);
        const Eigen::Vector3d pm = at(c, tm);
        if (depth < maxDepth && (pm - 0.5 * (p0 + p1)).norm() > tol) {
            refine(c, t0, tm, p0, pm, depth + 1, out);
            out.push_back(tm);
            refine(c, tm, t1, pm, p1, depth + 1, out);
        }
    }
};

}  // namespace

double modelDiagonal(const Model& model) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    for (const auto& p : model.patches)
        for (const auto& x : p.surface.points) {
            lo = lo.cwiseMin(x);
            hi = hi.cwiseMax(x);
        }
    return model.patches.empty() ? 0.0 : (hi - lo).norm();
}

PatchBoundary patchBoundary(const Patch& patch, double chordTolerance, double degenerateLength,
                            const SeamOptions& options) {
    const NurbsSurface& s = patch.surface;
    PatchBoundary out;
    std::vector<std::vector<int>> loopCurves;
    std::vector<bool> loopOuter;
    if (!patch.isTrimmed()) {
        const auto du = s.domainU(), dv = s.domainV();
        const Eigen::Vector2d c00(du[0], dv[0]), c10(du[1], dv[0]), c11(du[1], dv[1]), c01(du[0], dv[1]);
        out.curves = {line(c00, c10), line(c10, c11), line(c11, c01), line(c01, c00)};
        loopCurves.push_back({0, 1, 2, 3});
        loopOuter.push_back(true);
    } else {
        for (const auto& loop : patch.trims) {
            std::vector<int> ids;
            for (const auto& c : loop.curves) {
                ids.push_back(static_cast<int>(out.curves.size()));
                out.curves.push_back(c);
            }
            loopCurves.push_back(ids);
            loopOuter.push_back(loop.outer);
        }
    }
    const Sampler sampler{s, chordTolerance, options.maxRefinement};
    const int per = std::max(1, options.samplesPerSpan);
    for (std::size_t L = 0; L < loopCurves.size(); ++L) {
        BoundaryLoop loop;
        loop.outer = loopOuter[L];
        for (int ci : loopCurves[L]) {
            const NurbsCurve2& c = out.curves[ci];
            const auto dom = c.domain();
            // Breakpoints: the curve's own knots, and for a domain edge the surface's knots along it.
            std::vector<double> breaks = {dom[0]};
            std::vector<double> inner = distinctInside(c.knots, dom[0], dom[1]);
            if (!patch.isTrimmed()) {
                const Eigen::Vector2d a = c.points[0], b = c.points[1];
                const bool alongU = std::abs(b.x() - a.x()) > std::abs(b.y() - a.y());
                const auto& knots = alongU ? s.knotsU : s.knotsV;
                const double x0 = alongU ? a.x() : a.y(), x1 = alongU ? b.x() : b.y();
                for (double k : distinctInside(knots, std::min(x0, x1), std::max(x0, x1)))
                    inner.push_back((k - x0) / (x1 - x0));
                std::sort(inner.begin(), inner.end());
            }
            breaks.insert(breaks.end(), inner.begin(), inner.end());
            breaks.push_back(dom[1]);
            std::vector<double> ts;
            for (std::size_t k = 0; k + 1 < breaks.size(); ++k)
                for (int m = 0; m < per; ++m) ts.push_back(breaks[k] + (breaks[k + 1] - breaks[k]) * m / per);
            ts.push_back(dom[1]);
            std::vector<double> fine;
            std::vector<Eigen::Vector3d> pts(ts.size());
            for (std::size_t k = 0; k < ts.size(); ++k) pts[k] = sampler.at(c, ts[k]);
            double length = 0.0;
            for (std::size_t k = 0; k + 1 < ts.size(); ++k) {
                fine.push_back(ts[k]);
                sampler.refine(c, ts[k], ts[k + 1], pts[k], pts[k + 1], 0, fine);
                length += (pts[k + 1] - pts[k]).norm();
            }
            fine.push_back(dom[1]);
            const bool degenerate = length <= degenerateLength;
            for (std::size_t k = 0; k + 1 < fine.size(); ++k) {
                BoundaryVertex v;
                v.uv = c.evaluatePoint(fine[k]);
                v.point = s.evaluatePoint(v.uv.x(), v.uv.y());
                v.normal = robustNormal(s, v.uv);
                v.curve = ci;
                v.t = fine[k];
                v.degenerate = degenerate;
                loop.vertices.push_back(v);
                loop.segments.push_back({ci, fine[k], fine[k + 1]});
            }
        }
        // Kept region to the left: outer counter-clockwise, holes clockwise.
        detail::Loop2 poly;
        for (const auto& v : loop.vertices) poly.push_back(v.uv);
        const double area = detail::signedArea(poly);
        if ((area > 0.0) != loop.outer) {
            std::reverse(loop.vertices.begin(), loop.vertices.end());
            // The segment from new vertex k to k+1 is the old one from k+1 to k, reversed.
            std::vector<BoundarySegment> seg(loop.segments.size());
            const int n = static_cast<int>(seg.size());
            for (int k = 0; k < n; ++k) {
                const BoundarySegment& old = loop.segments[n - 1 - ((k + 1) % n)];
                seg[k] = {old.curve, old.t1, old.t0};
            }
            loop.segments = seg;
        }
        const int n = static_cast<int>(loop.vertices.size());
        for (int k = 0; k < n; ++k) {
            auto& v = loop.vertices[k];
            const auto& prev = loop.vertices[(k + n - 1) % n];
            const auto& next = loop.vertices[(k + 1) % n];
            v.length = 0.5 * ((v.point - prev.point).norm() + (next.point - v.point).norm());
            const Eigen::Vector3d d = next.point - prev.point;
            v.tangent = d.norm() > 0.0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::Zero();
        }
        out.loops.push_back(std::move(loop));
    }
    return out;
}

namespace {

struct SegmentRef {
    int patch, loop, segment;
};

struct Contact {
    int vertexLoop, vertex;
    int b, loopB, segmentB;
    Eigen::Vector2d uvB;
    Eigen::Vector3d normalB, tangentB;
};

/// Uniform hash grid over boundary segments.
class SegmentGrid {
public:
    SegmentGrid(double cell) : cell_(cell) {}
    long long key(long long x, long long y, long long z) const {
        return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
    }
    long long coord(double x) const { return static_cast<long long>(std::floor(x / cell_)); }
    void insert(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double pad, int id) {
        const Eigen::Vector3d lo = a.cwiseMin(b).array() - pad, hi = a.cwiseMax(b).array() + pad;
        for (long long x = coord(lo.x()); x <= coord(hi.x()); ++x)
            for (long long y = coord(lo.y()); y <= coord(hi.y()); ++y)
                for (long long z = coord(lo.z()); z <= coord(hi.z()); ++z) cells_[key(x, y, z)].push_back(id);
    }
    const std::vector<int>* at(const Eigen::Vector3d& p) const {
        auto it = cells_.find(key(coord(p.x()), coord(p.y()), coord(p.z())));
        return it == cells_.end() ? nullptr : &it->second;
    }

private:
    double cell_;
    std::unordered_map<long long, std::vector<int>> cells_;
};

double pointSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double& s) {
    const Eigen::Vector3d d = b - a;
    const double dd = d.squaredNorm();
    s = dd > 0.0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
    return (a + s * d - p).norm();
}

/// The spring of one contact: A at boundary vertex `v` of patch `a`, B where it projected.
Spring springOf(int a, const Contact& c, const BoundaryVertex& v, int seam) {
    Spring sp;
    sp.a = a;
    sp.b = c.b;
    sp.loopA = c.vertexLoop;
    sp.vertexA = c.vertex;
    sp.loopB = c.loopB;
    sp.segmentB = c.segmentB;
    sp.uvA = v.uv;
    sp.uvB = c.uvB;
    sp.seam = seam;
    return sp;
}

using detail::UnionFind;

/// The graph's sizes and tolerances (each patch's own: a scene of small and large objects,
/// or a model in metres or in microns, is sewn and sampled alike) and every patch's boundary.
void measureBoundaries(const Model& model, const SeamOptions& options, int threads, RunContext* context, SeamGraph& g) {
    const int n = static_cast<int>(model.patches.size());
    g.modelSize = modelDiagonal(model);
    const double size = g.modelSize > 0.0 ? g.modelSize : 1.0;
    g.patchSize.resize(n);
    g.chordTolerances.resize(n);
    double largest = 0.0;
    for (int p = 0; p < n; ++p) {
        g.patchSize[p] = std::max(controlDiagonal(model.patches[p].surface), 1e-300 * size);
        g.chordTolerances[p] = options.chordTolerance * g.patchSize[p];
        largest = std::max(largest, g.patchSize[p]);
    }
    g.tolerance = options.sewTolerance * largest;
    g.boundaries.resize(n);
    parallelFor(n, threads, context, [&](int p) {
        g.boundaries[p] = patchBoundary(model.patches[p], g.chordTolerances[p], options.sewTolerance * g.patchSize[p], options);
    });
}

/// Every non-degenerate boundary segment, in a hash grid padded by the largest tolerance.
struct SegmentIndex {
    std::vector<SegmentRef> segments;
    SegmentGrid grid{1.0};
};

SegmentIndex indexSegments(const SeamGraph& g) {
    const int n = static_cast<int>(g.boundaries.size());
    SegmentIndex out;
    std::vector<SegmentRef>& segments = out.segments;
    double total = 0.0;
    for (int p = 0; p < n; ++p)
        for (int L = 0; L < static_cast<int>(g.boundaries[p].loops.size()); ++L) {
            const auto& loop = g.boundaries[p].loops[L];
            const int m = static_cast<int>(loop.vertices.size());
            for (int k = 0; k < m; ++k) {
                if (loop.vertices[k].degenerate) continue;
                segments.push_back({p, L, k});
                total += (loop.vertices[(k + 1) % m].point - loop.vertices[k].point).norm();
            }
        }
    double maxChord = 0.0;
    for (double c : g.chordTolerances) maxChord = std::max(maxChord, c);
    const double pad = g.tolerance + maxChord;
    const double cell = std::max(4.0 * pad, segments.empty() ? 1.0 : 2.0 * total / segments.size());
    out.grid = SegmentGrid(cell);
    SegmentGrid& grid = out.grid;
    for (int id = 0; id < static_cast<int>(segments.size()); ++id) {
        const auto& r = segments[id];
        const auto& loop = g.boundaries[r.patch].loops[r.loop];
        const int m = static_cast<int>(loop.vertices.size());
        grid.insert(loop.vertices[r.segment].point, loop.vertices[(r.segment + 1) % m].point, pad, id);
    }
    return out;
}

/// Contact `ct` (its partner side) of boundary vertex `v` of patch a with patch b's boundary
/// segment r: the closest point on b's exact boundary curve (Gauss–Newton within the segment
/// and its neighbours), or false where that lies farther than the sewing tolerance.
bool projectOnto(const SeamGraph& g, const Model& model, const SeamOptions& options, int a, int b, const SegmentRef& r,
                 const BoundaryVertex& v, Contact& ct) {
    const auto& lb = g.boundaries[b].loops[r.loop];
    const BoundarySegment& seg = lb.segments[r.segment];
    const NurbsCurve2& c = g.boundaries[b].curves[seg.curve];
    const NurbsSurface& sb = model.patches[b].surface;
    const int m = static_cast<int>(lb.vertices.size());
    double s;
    pointSegment(v.point, lb.vertices[r.segment].point, lb.vertices[(r.segment + 1) % m].point, s);
    // Gauss–Newton on the exact boundary curve, within the segment and its neighbours.
    const double lo = std::min(seg.t0, seg.t1), hi = std::max(seg.t0, seg.t1);
    const auto dom = c.domain();
    const double tmin = std::max(dom[0], lo - (hi - lo)), tmax = std::min(dom[1], hi + (hi - lo));
    double t = seg.t0 + s * (seg.t1 - seg.t0);
    Eigen::Vector3d P;
    Eigen::Vector2d uv;
    for (int it = 0; it < 8; ++it) {
        const auto cu = c.evaluate(t);
        uv = cu[0];
        const SurfacePoint sp = sb.evaluate(uv.x(), uv.y(), 1);
        P = sp.p;
        const Eigen::Vector3d d = sp.du * cu[1].x() + sp.dv * cu[1].y();
        const double dd = d.squaredNorm();
        if (!(dd > 0.0)) break;
        const double step = (P - v.point).dot(d) / dd;
        const double tn = std::clamp(t - step, tmin, tmax);
        if (std::abs(tn - t) <= 1e-15 * (std::abs(t) + 1.0)) break;
        t = tn;
    }
    uv = c.evaluatePoint(t);
    P = sb.evaluatePoint(uv.x(), uv.y());
    if ((P - v.point).norm() > options.sewTolerance * std::max(g.patchSize[a], g.patchSize[b])) return false;
    ct.b = b;
    ct.loopB = r.loop;
    ct.segmentB = r.segment;
    ct.uvB = uv;
    ct.normalB = robustNormal(sb, uv);
    const Eigen::Vector3d dir = lb.vertices[(r.segment + 1) % m].point - lb.vertices[r.segment].point;
    ct.tangentB = dir.norm() > 0.0 ? Eigen::Vector3d(dir.normalized()) : Eigen::Vector3d::Zero();
    return true;
}

/// Every contact of patch a's boundary vertices with the boundaries of the patches it may
/// meet: per vertex, the closest segment of each partner within its tolerance, projected
/// onto the partner's exact boundary. A patch meets itself only away from the vertex.
std::vector<Contact> contactsOf(const SeamGraph& g, const Model& model, const SeamOptions& options,
                                const SegmentIndex& index, int a) {
    const std::vector<SegmentRef>& segments = index.segments;
    const SegmentGrid& grid = index.grid;
    std::vector<Contact> out;
    const auto& ba = g.boundaries[a];
    const auto du = model.patches[a].surface.domainU(), dv = model.patches[a].surface.domainV();
    for (int L = 0; L < static_cast<int>(ba.loops.size()); ++L)
        for (int k = 0; k < static_cast<int>(ba.loops[L].vertices.size()); ++k) {
            const BoundaryVertex& v = ba.loops[L].vertices[k];
            if (v.degenerate) continue;
            const auto* cands = grid.at(v.point);
            if (!cands) continue;
            // Closest segment per partner patch (candidates come in patch order).
            std::vector<std::pair<int, int>> best;  // (patch, segment id)
            std::vector<double> bestD;
            for (int id : *cands) {
                const SegmentRef& r = segments[id];
                if (!model.adjacent(a, r.patch)) continue;  // the topology says they do not meet
                const auto& lb = g.boundaries[r.patch].loops[r.loop];
                const int m = static_cast<int>(lb.vertices.size());
                double s;
                const double d = pointSegment(v.point, lb.vertices[r.segment].point,
                                              lb.vertices[(r.segment + 1) % m].point, s);
                // Sewn within sewTolerance of the larger patch, plus b's chordal error here.
                // The B-rep's own edge tolerance where it says the two share an edge.
                const double tolAB = std::max(options.sewTolerance * std::max(g.patchSize[a], g.patchSize[r.patch]),
                                              model.adjacencyToleranceOf(a, r.patch));
                if (d > tolAB + g.chordTolerances[r.patch]) continue;
                if (r.patch == a) {
                    // A patch meets itself only away from this vertex in the domain:
                    // not on the segments at the vertex, and at the closest point of
                    // the segment at least a quarter of the domain away in u or in v
                    // (a closed surface's seam is a whole period away; the segment's start
                    // would not do: a vertex in the middle of a long straight edge is near
                    // its own edge's start in 3D and far from it in the domain).
                    const int mk = static_cast<int>(ba.loops[L].vertices.size());
                    if (r.loop == L && (r.segment == k || r.segment == (k + mk - 1) % mk)) continue;
                    const Eigen::Vector2d uvs =
                        (1.0 - s) * lb.vertices[r.segment].uv + s * lb.vertices[(r.segment + 1) % m].uv;
                    if (std::abs(uvs.x() - v.uv.x()) < 0.25 * (du[1] - du[0]) &&
                        std::abs(uvs.y() - v.uv.y()) < 0.25 * (dv[1] - dv[0]))
                        continue;
                }
                auto it = std::find_if(best.begin(), best.end(), [&](auto& x) { return x.first == r.patch; });
                if (it == best.end()) {
                    best.emplace_back(r.patch, id);
                    bestD.push_back(d);
                } else if (d < bestD[it - best.begin()] ||
                           (d == bestD[it - best.begin()] && id < it->second)) {
                    bestD[it - best.begin()] = d;
                    it->second = id;
                }
            }
            std::sort(best.begin(), best.end());
            for (const auto& [b, id] : best) {
                Contact ct;
                if (projectOnto(g, model, options, a, b, segments[id], v, ct)) {
                    ct.vertexLoop = L;
                    ct.vertex = k;
                    out.push_back(ct);
                }
            }
        }
    return out;
}

/// Consecutive vertices of one loop in contact with the same partner (cyclically).
struct Run {
    int a, b, loop;
    std::vector<int> contacts;  // indices into contacts[a]
};

/// The runs of every patch's contacts; `selfPatches` gets the patches whose loops touch
/// themselves at two vertices or more (a closed surface's seam), ascending.
std::vector<Run> runsOf(const SeamGraph& g, const std::vector<std::vector<Contact>>& contacts,
                        std::vector<int>& selfPatches) {
    const int n = static_cast<int>(contacts.size());
    std::vector<Run> runs;
    for (int a = 0; a < n; ++a) {
        const auto& ba = g.boundaries[a];
        for (int L = 0; L < static_cast<int>(ba.loops.size()); ++L) {
            const int m = static_cast<int>(ba.loops[L].vertices.size());
            // partner -> per vertex contact index
            std::vector<int> partners;
            for (const auto& c : contacts[a])
                if (c.vertexLoop == L && std::find(partners.begin(), partners.end(), c.b) == partners.end())
                    partners.push_back(c.b);
            std::sort(partners.begin(), partners.end());
            for (int b : partners) {
                std::vector<int> at(m, -1);
                for (int ci = 0; ci < static_cast<int>(contacts[a].size()); ++ci)
                    if (contacts[a][ci].vertexLoop == L && contacts[a][ci].b == b) at[contacts[a][ci].vertex] = ci;
                if (b == a) {
                    int count = 0;
                    for (int x : at) count += x >= 0;
                    if (count >= 2) selfPatches.push_back(a);
                    continue;
                }
                // Start after a gap so that a run wrapping past vertex 0 stays whole.
                int start = 0;
                while (start < m && at[start] >= 0) ++start;
                if (start == m) start = 0;  // the whole loop is in contact
                std::vector<int> cur;
                auto flush = [&]() {
                    if (cur.size() >= 2) {
                        runs.push_back({a, b, L, cur});
                    }
                    cur.clear();
                };
                for (int q = 0; q < m; ++q) {
                    const int k = (start + q) % m;
                    if (at[k] >= 0)
                        cur.push_back(at[k]);
                    else
                        flush();
                }
                flush();
            }
        }
    }
    std::sort(selfPatches.begin(), selfPatches.end());
    selfPatches.erase(std::unique(selfPatches.begin(), selfPatches.end()), selfPatches.end());
    return runs;
}

/// The seams: runs of the two sides that share boundary are one seam (union–find over the
/// vertices each run's contacts land between), each contact a spring weighted by the
/// boundary length it stands for along its run.
void sewRuns(const std::vector<Run>& runs, const std::vector<std::vector<Contact>>& contacts, SeamGraph& g) {
    UnionFind uf(static_cast<int>(runs.size()));
    const int n = static_cast<int>(contacts.size());
    std::vector<std::unordered_map<long long, int>> vertexRun(n);  // (loop, vertex, partner) -> run
    auto vkey = [](int loop, int vertex, int partner) {
        return (static_cast<long long>(loop) << 40) ^ (static_cast<long long>(vertex) << 20) ^ partner;
    };
    for (int r = 0; r < static_cast<int>(runs.size()); ++r)
        for (int ci : runs[r].contacts) {
            const Contact& c = contacts[runs[r].a][ci];
            vertexRun[runs[r].a][vkey(c.vertexLoop, c.vertex, runs[r].b)] = r;
        }
    for (int r = 0; r < static_cast<int>(runs.size()); ++r) {
        const Run& run = runs[r];
        for (int ci : run.contacts) {
            const Contact& c = contacts[run.a][ci];
            const int m = static_cast<int>(g.boundaries[c.b].loops[c.loopB].vertices.size());
            for (int k : {c.segmentB, (c.segmentB + 1) % m}) {
                auto it = vertexRun[c.b].find(vkey(c.loopB, k, run.a));
                if (it != vertexRun[c.b].end()) uf.unite(r, it->second);
            }
        }
    }
    std::unordered_map<int, int> seamOf;  // union root -> seam index
    for (int r = 0; r < static_cast<int>(runs.size()); ++r) {
        const int root = uf.find(r);
        auto it = seamOf.find(root);
        int sid;
        if (it == seamOf.end()) {
            sid = static_cast<int>(g.seams.size());
            seamOf[root] = sid;
            Seam s;
            s.a = std::min(runs[r].a, runs[r].b);
            s.b = std::max(runs[r].a, runs[r].b);
            g.seams.push_back(s);
        } else {
            sid = it->second;
        }
        const Run& run = runs[r];
        // Quadrature lengths along the run only (not the loop edges that leave the seam).
        std::vector<double> runLength(run.contacts.size(), 0.0);
        {
            const auto& loop = g.boundaries[run.a].loops[run.loop];
            const int m = static_cast<int>(loop.vertices.size());
            for (std::size_t q = 0; q + 1 < run.contacts.size(); ++q) {
                const int k0 = contacts[run.a][run.contacts[q]].vertex, k1 = contacts[run.a][run.contacts[q + 1]].vertex;
                if ((k0 + 1) % m != k1) continue;
                const double e = (loop.vertices[k1].point - loop.vertices[k0].point).norm();
                runLength[q] += 0.5 * e;
                runLength[q + 1] += 0.5 * e;
            }
        }
        for (std::size_t q = 0; q < run.contacts.size(); ++q) {
            const int ci = run.contacts[q];
            const Contact& c = contacts[run.a][ci];
            const BoundaryVertex& v = g.boundaries[run.a].loops[c.vertexLoop].vertices[c.vertex];
            Spring sp = springOf(run.a, c, v, sid);
            sp.length = runLength[q];
            sp.normalDot = v.normal.dot(c.normalB);      // sign fixed below, per seam
            sp.weight = v.tangent.dot(c.tangentB);       // temporarily: tangent agreement
            g.seams[sid].springs.push_back(static_cast<int>(g.springs.size()));
            g.springs.push_back(sp);
        }
    }
}

/// Each seam's relative orientation (agreeing sides run their shared boundary oppositely),
/// its springs' normal agreement and weights, its weight, mean normal agreement and length.
void weighSeams(SeamGraph& g) {
    for (Seam& s : g.seams) {
        double tangent = 0.0, lengthA = 0.0, lengthB = 0.0, dot = 0.0;
        for (int id : s.springs) {
            const Spring& sp = g.springs[id];
            const double l = sp.length;
            tangent += l * sp.weight;
            (sp.a == s.a ? lengthA : lengthB) += l;
        }
        // Loops keep their region to the left, so agreeing sides run the shared boundary oppositely.
        s.relativeOrientation = tangent <= 0.0 ? 1 : -1;
        double wl = 0.0;
        for (int id : s.springs) {
            Spring& sp = g.springs[id];
            const double l = sp.length;
            sp.normalDot = std::clamp(sp.normalDot * s.relativeOrientation, -1.0, 1.0);
            sp.weight = std::pow(10.0, sp.normalDot) * l;
            s.weight += sp.weight;
            dot += l * sp.normalDot;
            wl += l;
        }
        s.normalDot = wl > 0.0 ? dot / wl : 1.0;
        s.length = std::max(lengthA, lengthB);
    }
}

/// A self seam keeps its point pairs as springs (a == b): never sewn, but the adjustment
/// moves both sides alike so that the cut does not open or overlap.
void addSelfSeams(const std::vector<int>& selfPatches, const std::vector<std::vector<Contact>>& contacts, SeamGraph& g) {
    for (int p : selfPatches) {
        Seam s;
        s.a = s.b = p;
        s.self = true;
        const int sid = static_cast<int>(g.seams.size());
        for (const Contact& c : contacts[p]) {
            if (c.b != p) continue;
            const BoundaryVertex& v = g.boundaries[p].loops[c.vertexLoop].vertices[c.vertex];
            Spring sp = springOf(p, c, v, sid);
            sp.weight = v.length;
            s.springs.push_back(static_cast<int>(g.springs.size()));
            s.length += 0.5 * v.length;
            g.springs.push_back(sp);
        }
        g.seams.push_back(s);
    }
}

}  // namespace

SeamGraph buildSeams(const Model& model, const SeamOptions& options, RunContext* context) {
    SeamGraph g;
    const int n = static_cast<int>(model.patches.size());
    const int threads = context ? context->threads() : 0;
    measureBoundaries(model, options, threads, context, g);
    const SegmentIndex index = indexSegments(g);
    std::vector<std::vector<Contact>> contacts(n);
    parallelFor(n, threads, context, [&](int a) { contacts[a] = contactsOf(g, model, options, index, a); });
    if (context) context->throwIfCancelled();
    std::vector<int> selfPatches;
    const std::vector<Run> runs = runsOf(g, contacts, selfPatches);
    sewRuns(runs, contacts, g);
    weighSeams(g);
    addSelfSeams(selfPatches, contacts, g);
    return g;
}

}  // namespace nurbs_atlas
