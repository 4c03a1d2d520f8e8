// The tolerance, fold-over and overlap tests of sewn charts (stages.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "nurbs_atlas/metrics.h"

#include "basis_row.h"
#include "charts/stages.h"
#include "quadrature.h"

namespace nurbs_atlas::detail {
namespace {

/// How far the map from texture to surface at one sample is from an isometry, as the
/// smallest tolerance t it keeps: area σ = Γγ within [1/(1+t), 1+t] and angle Γ/γ within
/// 1+t (Γ ≥ γ its singular values, G = JᵀJ with eigenvalues Γ², γ²). Infinite where it
/// degenerates.
double deviation(const Eigen::Matrix2d& G) {
    const double tr = G.trace(), d = std::max(G.determinant(), 0.0);
    const double disc = std::sqrt(std::max(0.25 * tr * tr - d, 0.0));
    const double big2 = 0.5 * tr + disc, small2 = std::max(0.5 * tr - disc, 0.0);
    if (!(small2 > 0.0)) return std::numeric_limits<double>::infinity();
    const double sigma = std::sqrt(big2 * small2), angle = std::sqrt(big2 / small2);
    return std::max({sigma, 1.0 / sigma, angle}) - 1.0;
}

SpringPoints springPointsOf(const SeamGraph& g) {
    const int n = static_cast<int>(g.boundaries.size());
    SpringPoints out(n);
    for (int p = 0; p < n; ++p) {
        out[p].resize(g.boundaries[p].loops.size());
        for (std::size_t L = 0; L < out[p].size(); ++L) out[p][L].resize(g.boundaries[p].loops[L].vertices.size());
    }
    for (const Spring& sp : g.springs) out[sp.b][sp.loopB][sp.segmentB].push_back(sp.uvB);
    for (int p = 0; p < n; ++p)
        for (std::size_t L = 0; L < out[p].size(); ++L) {
            const auto& vs = g.boundaries[p].loops[L].vertices;
            for (std::size_t k = 0; k < vs.size(); ++k) {
                auto& pts = out[p][L][k];
                if (pts.empty()) continue;
                const Eigen::Vector2d a = vs[k].uv, d = vs[(k + 1) % vs.size()].uv - a;
                const double dd = d.squaredNorm();
                std::vector<std::pair<double, Eigen::Vector2d>> keyed;
                for (const auto& x : pts) {
                    const double t = dd > 0.0 ? (x - a).dot(d) / dd : 0.0;
                    if (t > 1e-9 && t < 1.0 - 1e-9) keyed.emplace_back(t, x);  // a point at a vertex is there already
                }
                std::sort(keyed.begin(), keyed.end(), [](const auto& x, const auto& y) {
                    return x.first < y.first || (x.first == y.first && (x.second.x() < y.second.x() ||
                                                                        (x.second.x() == y.second.x() && x.second.y() < y.second.y())));
                });
                pts.clear();
                for (const auto& [t, x] : keyed) pts.push_back(x);
            }
        }
    return out;
}

}  // namespace

HealthSamples healthSamples(const Patch& patch, const TextureSurface& texture) {
    const NurbsSurface& s = patch.surface;
    const auto polys = patch.isTrimmed() ? trimPolygons(patch, 8) : std::vector<std::vector<Eigen::Vector2d>>{};
    // Over the trim's box (a trimmed face may keep a small part of its domain).
    const auto [du, dv] = keptDomain(patch, polys);
    // Fold-overs: 12 cell centres per direction, two lines just inside the border, where the
    // adjustment moves the net most (a fold often sits in a corner), and the middle of
    // every knot span of the texture (a long strip of many spans can fold between the 12),
    // at most 24 of those. The share outside the tolerance: the 12 × 12 cell centres,
    // weighted by their surface area.
    auto params = [&](const std::array<double, 2>& d, const std::vector<double>& knots, std::vector<double>& x,
                      std::vector<char>& cell) {
        std::vector<std::pair<double, bool>> ts = {{0.002, false}, {0.02, false}, {0.98, false}, {0.998, false}};
        for (int k = 0; k < 12; ++k) ts.push_back({(k + 0.5) / 12, true});
        for (auto& e : ts) e.first = d[0] + (d[1] - d[0]) * e.first;
        std::vector<double> inSpans;
        for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
            const double a = std::max(knots[k], d[0]), b = std::min(knots[k + 1], d[1]);
            if (!(b > a)) continue;
            inSpans.push_back(0.5 * (a + b));
        }
        const std::size_t room = 24;
        for (std::size_t k = 0; k < std::min(room, inSpans.size()); ++k)
            ts.push_back({inSpans[inSpans.size() <= room ? k : k * inSpans.size() / room], false});
        std::sort(ts.begin(), ts.end());
        for (const auto& [t, c] : ts) {
            x.push_back(t);
            cell.push_back(c);
        }
    };
    HealthSamples out;
    params(du, texture.knotsU, out.u, out.cellU);
    params(dv, texture.knotsV, out.v, out.cellV);
    const std::size_t nu = out.u.size();
    out.used.assign(nu * out.v.size(), 0);
    out.form.assign(nu * out.v.size(), Eigen::Vector4d::Zero());
    const std::vector<char> inside = insideTrimGrid(polys, out.u, out.v);
    for (std::size_t j = 0; j < out.v.size(); ++j) {
        for (std::size_t i = 0; i < nu; ++i) {
            if (!inside[j * nu + i]) continue;
            const SurfacePoint p = s.evaluate(out.u[i], out.v[j], 1);
            const double dA = p.du.cross(p.dv).norm();
            if (!(dA > 0.0)) continue;
            out.used[j * nu + i] = 1;
            out.form[j * nu + i] = Eigen::Vector4d(p.du.squaredNorm(), p.du.dot(p.dv), p.dv.squaredNorm(), dA);
        }
    }
    out.basisU = gridBasis(texture.knotsU, texture.orderU, texture.countU, out.u);
    out.basisV = gridBasis(texture.knotsV, texture.orderV, texture.countV, out.v);
    return out;
}

PatchHealth patchHealth(const HealthSamples& smp, const TextureSurface& texture, int orientation, double t, double t2) {
    PatchHealth out;
    double all = 0.0, bad = 0.0, bad2 = 0.0;
    std::vector<std::pair<double, double>> devs;  // (deviation, area) per cell
    const std::size_t nu = smp.u.size();
    forEachJacobian(texture, smp.basisU, smp.basisV, smp.used, [&](std::size_t k, const Eigen::Vector2d& tu,
                                                                  const Eigen::Vector2d& tv) {
        const Eigen::Vector4d& I = smp.form[k];
        const double dA = I[3];
        Eigen::Matrix2d JT;
        JT << tu, tv;
        const double det = JT.determinant() * orientation;
        const bool cell = smp.cellU[k % nu] && smp.cellV[k / nu];
        if (!(det > 0.0)) {
            ++out.foldovers;
            if (!cell) return;
            all += dA;
            bad += dA;
            bad2 += dA;
            devs.emplace_back(std::numeric_limits<double>::infinity(), dA);
            return;
        }
        if (!cell) return;
        // G = JᵀJ of the map J = J_S J_T⁻¹ from texture to surface: J_T⁻ᵀ (J_Sᵀ J_S) J_T⁻¹.
        const Eigen::Matrix2d M = JT.inverse();
        Eigen::Matrix2d form;
        form << I[0], I[1], I[1], I[2];
        const Eigen::Matrix2d G = M.transpose() * form * M;
        all += dA;
        const double dev = deviation(G);
        if (!(dev <= t)) bad += dA;
        if (!(dev <= t2)) bad2 += dA;
        devs.emplace_back(dev, dA);
    });
    out.outside = all > 0.0 ? bad / all : 0.0;
    out.outside2 = all > 0.0 ? bad2 / all : 0.0;
    std::sort(devs.begin(), devs.end());
    double kept = 0.0;
    for (const auto& [dev, dA] : devs) {
        out.within95 = dev;
        kept += dA;
        if (kept >= (1.0 - kOutsideShare) * all) break;
    }
    out.deviations.resize(devs.size());
    out.tail.assign(devs.size() + 1, 0.0);
    for (std::size_t i = devs.size(); i-- > 0;) {
        out.deviations[i] = devs[i].first;
        out.tail[i] = out.tail[i + 1] + (all > 0.0 ? devs[i].second / all : 0.0);
    }
    return out;
}

double PatchHealth::outsideAt(double s) const {
    // Samples whose deviation is not within s (dev > s, or infinite): those past the last ≤ s.
    const auto first = std::upper_bound(deviations.begin(), deviations.end(), s) - deviations.begin();
    return tail[static_cast<std::size_t>(first)];
}

PatchHealth patchHealth(const Patch& patch, const TextureSurface& texture, int orientation, double t, double t2) {
    return patchHealth(healthSamples(patch, texture), texture, orientation, t, t2);
}

Box2 hullOf(const TextureSurface& t) {
    Box2 b;
    for (const auto& x : t.points) b.add(x);
    return b;
}

ChartChecks::ChartChecks(const ChartInputs& in, const RigidPlacement& rigid, std::vector<PatchPlacement>& placements,
                         ChartStats& stats)
    : in_(in), rigid_(rigid), placements_(placements), stats_(stats), t_(in.opt.threshold),
      springPoints_(springPointsOf(in.g)) {
    const int n = static_cast<int>(in.model.patches.size());
    samples_.resize(n);
    ownFolds_.assign(n, -1);
    foldNodes_.resize(n);
    foldOnce_ = std::make_unique<std::once_flag[]>(n);
    outlineRows_.resize(n);
    outlineOnce_ = std::make_unique<std::once_flag[]>(n);
    parallelFor(n, in.threads, in.context, [&](int p) { samples_[p] = healthSamples(in.model.patches[p], rigid.local[p]); });
    setTolerance(t_);
}

void ChartChecks::setTolerance(double t, const std::vector<double>& later) {
    t_ = t;
    levels_ = {t};
    for (double s : later)
        if (s > t) levels_.push_back(s);
    const int n = static_cast<int>(in_.model.patches.size());
    healthy_.resize(n);
    parallelFor(n, in_.threads, in_.context, [&](int p) {
        healthy_[p] = patchHealth(samples_[p], rigid_.local[p], placements_[p].orientation, t);
    });
    // A patch whose own flattening leaves more than kOutsideShare of its area outside the
    // tolerance cannot keep it in any chart: it is reported, and joins one only where that
    // leaves it about as it was (broken()).
    stats_.patchesBeyondTolerance = 0;
    for (int p = 0; p < n; ++p) {
        placements_[p].beyondTolerance = healthy_[p].outside > kOutsideShare;
        stats_.patchesBeyondTolerance += placements_[p].beyondTolerance;
    }
}

Region2 ChartChecks::outline(int p, const TextureSurface& t) const {
    OutlineRows& o = outlineRows_[p];
    std::call_once(outlineOnce_[p], [&]() {
        // The points in order along each loop: every boundary vertex, then the other sides'
        // spring points on its segment (see SpringPoints).
        const PatchBoundary& b = in_.g.boundaries[p];
        const auto& extra = springPoints_[p];
        std::vector<std::pair<int, double>> row;
        auto add = [&](const Eigen::Vector2d& uv) {
            rationalBasisRow(t, uv.x(), uv.y(), row);
            for (const auto& [i, v] : row) {
                o.index.push_back(i);
                o.value.push_back(v);
            }
            o.start.push_back(static_cast<int>(o.index.size()));
        };
        o.start.push_back(0);
        for (std::size_t L = 0; L < b.loops.size(); ++L) {
            const auto& vs = b.loops[L].vertices;
            for (std::size_t k = 0; k < vs.size(); ++k) {
                add(vs[k].uv);
                for (const auto& x : extra[L][k]) add(x);
            }
            o.loopEnd.push_back(static_cast<int>(o.start.size()) - 1);
        }
    });
    Region2 r;
    r.reserve(o.loopEnd.size());
    for (int k = 0, L = 0; L < static_cast<int>(o.loopEnd.size()); ++L) {
        Loop2 loop;
        loop.reserve(o.loopEnd[L] - k);
        for (; k < o.loopEnd[L]; ++k) {
            Eigen::Vector2d x = Eigen::Vector2d::Zero();
            for (int e = o.start[k]; e < o.start[k + 1]; ++e) x += o.value[e] * t.points[o.index[e]];
            loop.push_back(x);
        }
        r.push_back(std::move(loop));
    }
    return r;
}

long ChartChecks::exactFolds(int p, const TextureSurface& t) {
    FoldNodes& f = foldNodes_[p];
    const Patch& patch = in_.model.patches[p];
    std::call_once(foldOnce_[p], [&]() {
        // accumulateContinuous's nodes: 3 Gauss–Legendre points per cell; a node counts where
        // it is inside the trim and the surface has area there (the quadrature skips the rest),
        // the surface's derivatives taken on the grid as the quadrature takes them.
        const NurbsSurface& s = patch.surface;
        std::vector<double> gx, gw;
        gaussLegendre(3, gx, gw);
        const std::vector<double> u = cellNodes(cellEdges(s.knotsU, s.orderU, s.countU, 4), gx);
        const std::vector<double> v = cellNodes(cellEdges(s.knotsV, s.orderV, s.countV, 4), gx);
        const auto polys = trimPolygons(patch);
        const std::vector<char> inside = insideTrimGrid(polys, u, v);
        f.counts.assign(inside.size(), 0);
        forEachJacobian(s, gridBasis(s.knotsU, s.orderU, s.countU, u), gridBasis(s.knotsV, s.orderV, s.countV, v),
                        inside, [&](std::size_t k, const Eigen::Vector3d& du, const Eigen::Vector3d& dv) {
                            const double dA = du.cross(dv).norm();
                            f.counts[k] = dA > 0.0 && std::isfinite(dA);
                        });
        f.basisU = gridBasis(t.knotsU, t.orderU, t.countU, u);
        f.basisV = gridBasis(t.knotsV, t.orderV, t.countV, v);
        ownFolds_[p] = countFolds(p, rigid_.local[p]);
    });
    return countFolds(p, t);
}

bool cannotFold(const TextureSurface& t, int i0, int j0, double orientation) {
    const int ku = t.orderU, kv = t.orderV;
    const double w = t.weight(i0, j0);
    for (int b = 0; b < kv; ++b)
        for (int a = 0; a < ku; ++a)
            if (t.weight(i0 + a, j0 + b) != w) return false;
    if ((ku - 1) * kv > 64 || ku * (kv - 1) > 64) return false;  // orders above 8: not proven
    std::array<Eigen::Vector2d, 64> du, dv;
    int nu = 0, nv = 0;
    for (int b = 0; b < kv; ++b)
        for (int a = 0; a + 1 < ku; ++a) du[nu++] = t.point(i0 + a + 1, j0 + b) - t.point(i0 + a, j0 + b);
    for (int b = 0; b + 1 < kv; ++b)
        for (int a = 0; a < ku; ++a) dv[nv++] = t.point(i0 + a, j0 + b + 1) - t.point(i0 + a, j0 + b);
    std::array<double, 64> lu, lv;  // squared lengths
    for (int k = 0; k < nu; ++k) lu[k] = du[k].squaredNorm();
    for (int l = 0; l < nv; ++l) lv[l] = dv[l].squaredNorm();
    for (int k = 0; k < nu; ++k)
        for (int l = 0; l < nv; ++l) {
            const double c = orientation * (du[k].x() * dv[l].y() - du[k].y() * dv[l].x());
            if (!(c > 0.0 && c * c > 1e-8 * lu[k] * lv[l])) return false;
        }
    return true;
}

long ChartChecks::countFolds(int p, const TextureSurface& t) const {
    const FoldNodes& f = foldNodes_[p];
    const double orientation = placements_[p].orientation;
    // Only the nodes on knot-span cells where the texture might fold are looked at: a cell that
    // cannot fold has none there.
    const std::vector<int>& fu = f.basisU.first;
    const std::vector<int>& fv = f.basisV.first;
    const std::size_t nu = fu.size();
    std::vector<char> use = f.counts;
    // Per cell by its first control point (i0, j0): -1 not yet known, 1 cannot fold, 0 might.
    std::vector<signed char> cell(static_cast<std::size_t>(t.countU) * t.countV, -1);
    for (std::size_t j = 0; j < fv.size(); ++j)
        for (std::size_t i = 0; i < nu; ++i) {
            char& u = use[j * nu + i];
            if (!u) continue;
            signed char& c = cell[static_cast<std::size_t>(fv[j]) * t.countU + fu[i]];
            if (c < 0) c = cannotFold(t, fu[i], fv[j], orientation) ? 1 : 0;
            if (c) u = 0;
        }
    long folds = 0;
    forEachJacobian(t, f.basisU, f.basisV, use, [&](std::size_t, const Eigen::Vector2d& tu, const Eigen::Vector2d& tv) {
        folds += orientation * (tu.x() * tv.y() - tu.y() * tv.x()) < 0.0;
    });
    return folds;
}

std::vector<char> ChartChecks::broken(const std::vector<TextureSurface>& tex, const std::vector<std::vector<int>>& groups,
                                      std::vector<double>* need, bool exactFoldTest) {
    const double t = t_;
    constexpr double kNever = std::numeric_limits<double>::infinity();
    std::vector<int> list;
    for (const auto& grp : groups)
        if (grp.size() > 1) list.insert(list.end(), grp.begin(), grp.end());
    std::vector<char> broken(in_.model.patches.size(), 0);
    if (need) need->assign(in_.model.patches.size(), 0.0);
    parallelFor(static_cast<int>(list.size()), in_.threads, in_.context, [&](int i) {
        const int p = list[i];
        const bool beyond = placements_[p].beyondTolerance;
        const PatchHealth h = patchHealth(samples_[p], tex[p], placements_[p].orientation, t,
                                          beyond ? healthy_[p].within95 : 0.0);
        // A patch beyond the tolerance keeps its own 95 % level, and at this and every later
        // tolerance below that level about the share within it its own flattening keeps. Once
        // a later tolerance reaches the level the patch passes the ordinary test with the same
        // textures: a join that passes now passes at every later tolerance.
        bool within = beyond ? h.outside2 <= kOutsideShare : h.outside <= kOutsideShare;
        if (beyond) within = within && keepsOwnShare(p, h, 0);
        broken[p] = h.foldovers > healthy_[p].foldovers || !within;
        // Fold-overs at the reported quadrature's nodes too: sewing can fold a tiny region
        // of extreme stretch (next to a pole) between the samples, where they show nothing.
        bool folds = h.foldovers > healthy_[p].foldovers;
        if (!broken[p] && exactFoldTest) {
            const long now = exactFolds(p, tex[p]);  // makes ownFolds_[p] the first time
            folds = now > ownFolds_[p];
            broken[p] = folds;
        }
        if (need) (*need)[p] = folds ? kNever : within ? t : leastPassing(p, h);
    });
    return broken;
}

bool ChartChecks::keepsOwnShare(int p, const PatchHealth& h, std::size_t from) const {
    const PatchHealth& own = healthy_[p];
    for (std::size_t j = from; j < levels_.size() && levels_[j] < own.within95; ++j)
        if (!(h.outsideAt(levels_[j]) <= own.outsideAt(levels_[j]) + kBeyondSlack)) return false;
    return true;
}

// The test of broken() at each later tolerance in turn, from the textures' deviations: a
// patch beyond the current tolerance may be within a later one (its own flattening keeps it
// on all but kOutsideShare of its area there), where the ordinary test applies.
double ChartChecks::leastPassing(int p, const PatchHealth& h) const {
    const PatchHealth& own = healthy_[p];
    for (std::size_t j = 1; j < levels_.size(); ++j) {
        const double s = levels_[j];
        const bool beyond = own.outsideAt(s) > kOutsideShare;
        if (beyond ? h.outsideAt(own.within95) <= kOutsideShare && keepsOwnShare(p, h, j) : h.outsideAt(s) <= kOutsideShare)
            return s;
    }
    return std::numeric_limits<double>::infinity();
}

// Outlines of two sewn patches have a vertex at every spring point of their seam on both
// sides (SpringPoints), so along it they stray apart only by the gaps that are left: the
// band within which two outlines count as one seam is twice the widest sewn gap of the
// pair in the textures tested, and at least 1e-7 of the patches' size (rounding). A band
// of the polylines' chordal error would hide the thin wedges where a fan of sewn patches
// around a corner adds up to more than a full turn.
double ChartChecks::band(const std::vector<TextureSurface>& tex, int p, int q, const std::vector<char>& active) const {
    const SeamGraph& g = in_.g;
    double gap = 0.0;
    for (int k : rigid_.incident[p]) {
        const Spring& sp = g.springs[k];
        if (!active[k] || sp.a == sp.b || (sp.a != q && sp.b != q)) continue;
        gap = std::max(gap, (rigid_.rows.at(tex[sp.a], k, true) - rigid_.rows.at(tex[sp.b], k, false)).norm());
    }
    return std::max(2.0 * gap, 1e-7 * std::max(g.patchSize[p], g.patchSize[q]));
}

std::vector<std::pair<int, int>> ChartChecks::overlapping(const std::vector<TextureSurface>& tex,
                                                        const std::vector<std::pair<int, int>>& candidates,
                                                        std::size_t limit, const std::vector<char>* active, double share) const {
    const std::vector<char>& sewn = active ? *active : rigid_.active;
    const double allowedShare = share < 0.0 ? in_.opt.overlapTolerance : share;
    std::vector<int> patches;
    for (const auto& [p, q] : candidates) patches.insert(patches.end(), {p, q});
    std::sort(patches.begin(), patches.end());
    patches.erase(std::unique(patches.begin(), patches.end()), patches.end());
    auto at = [&](int p) { return std::lower_bound(patches.begin(), patches.end(), p) - patches.begin(); };
    const int m = static_cast<int>(patches.size());
    std::vector<Region2> region(m);
    std::vector<double> area(m);
    std::vector<Box2> box(m);
    std::vector<char> outlined(m, 0);
    std::vector<char> bad(candidates.size(), 0);
    std::vector<std::pair<int, int>> out;
    // In steps of a few candidates where only the first `limit` overlaps are wanted (a trial
    // that fails on an overlap usually overlaps early: its last overlaps come first), each
    // step outlining only the patches it needs; the candidates of a step in parallel.
    const std::size_t step = limit < candidates.size() ? 8 : std::max<std::size_t>(candidates.size(), 1);
    std::vector<int> need;
    for (std::size_t from = 0; from < candidates.size() && out.size() < limit; from += step) {
        const std::size_t to = std::min(candidates.size(), from + step);
        need.clear();
        for (std::size_t k = from; k < to; ++k)
            for (int p : {candidates[k].first, candidates[k].second}) {
                const auto i = at(p);
                if (!outlined[i]) {
                    outlined[i] = 1;
                    need.push_back(static_cast<int>(i));
                }
            }
        parallelFor(static_cast<int>(need.size()), in_.threads, in_.context, [&](int n) {
            const int i = need[n], p = patches[i];
            region[i] = outline(p, tex[p]);
            area[i] = std::abs(regionArea(region[i]));
            box[i] = regionBox(region[i]);
        });
        parallelFor(static_cast<int>(to - from), in_.threads, in_.context, [&](int n) {
            const std::size_t k = from + n;
            const auto [p, q] = candidates[k];
            const auto i = at(p), j = at(q);
            if (!box[i].overlaps(box[j])) return;
            const double allowed = allowedShare * std::min(area[i], area[j]);
            bad[k] = intersectionArea(region[i], region[j], band(tex, p, q, sewn), allowed) > allowed;
        });
        for (std::size_t k = from; k < to && out.size() < limit; ++k)
            if (bad[k]) out.push_back(candidates[k]);
    }
    return out;
}

std::vector<std::pair<int, int>> ChartChecks::overlapsWithin(const std::vector<TextureSurface>& tex,
                                                           const std::vector<std::vector<int>>& charts) const {
    std::vector<std::pair<int, int>> pairs;
    for (const auto& ch : charts) {
        std::vector<Box2> hull;
        for (int p : ch) hull.push_back(hullOf(tex[p]));
        for (std::size_t i = 0; i < ch.size(); ++i)
            for (std::size_t j = i + 1; j < ch.size(); ++j)
                if (hull[i].overlaps(hull[j])) pairs.emplace_back(ch[i], ch[j]);
    }
    return overlapping(tex, pairs);
}

}  // namespace nurbs_atlas::detail
