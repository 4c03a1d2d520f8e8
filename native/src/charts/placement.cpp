// Stages 2–4 of buildCharts: every patch placed rigidly in chart space (stages.h).
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <set>

#include "charts/stages.h"

namespace nurbs_atlas::detail {
namespace {

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

TextureSurface transformed(const TextureSurface& t, bool mirror) {
    TextureSurface out = t;
    if (mirror)
        for (auto& p : out.points) p.x() = -p.x();
    return out;
}

std::vector<Eigen::Vector2d> outlineLocal(const PatchBoundary& b, int loop, const TextureSurface& t) {
    std::vector<Eigen::Vector2d> out;
    for (const auto& v : b.loops[loop].vertices) out.push_back(t.evaluatePoint(v.uv.x(), v.uv.y()));
    return out;
}

/// The rigid placement's solver: relaxation of single patches (§5.4), the start along
/// spanning trees (§5.1) and Gauss–Newton on the motions of a component.
struct Solver : RigidPlacement {
    Solver(const SeamGraph& graph, const ChartOptions& options)
        : g(graph), opt(options), weightKey(seamWeightKeys(graph)) {}
    const SeamGraph& g;
    const ChartOptions& opt;
    const std::vector<double> weightKey;  // per seam: seamWeightKeys()
    int n = 0;
    const RunContext* context = nullptr;  // cancellation, checked per relaxation step and Newton iteration

    void setTheta(int p, double t) {
        theta[p] = t;
        R[p] = rot(t);
    }

    Eigen::Vector2d end(int s, bool aSide) const { return RigidPlacement::end(g, s, aSide); }
    double clampRotation(int p, double t) const {
        if (!(alpha[p] < kPi)) return t;
        const double d = std::clamp(wrapAngle(t - theta0[p]), -alpha[p], alpha[p]);
        return theta0[p] + d;
    }

    /// Best rigid motion of patch p against fixed neighbours; returns how far its sewn points moved.
    /// Seam k seen from patch p: (its centroid on p's side, on the other's, Σ w x'y'ᵀ from p to the other).
    void sideOf(int k, int p, Eigen::Vector2d& own, Eigen::Vector2d& other, Eigen::Matrix2d& M) const {
        const SeamMoments& mo = moments[k];
        const bool aSide = g.seams[k].a == p;
        own = aSide ? mo.xbar : mo.ybar;
        other = aSide ? mo.ybar : mo.xbar;
        M = aSide ? mo.M : Eigen::Matrix2d(mo.M.transpose());
    }

    /// One sewn seam of the patch being relaxed: its weight, its two centroids placed
    /// (this patch's side, the other's) and R_p M R_qᵀ.
    struct SeamEnds {
        double W;
        Eigen::Vector2d mine, theirs;
        Eigen::Matrix2d turned;
    };
    std::vector<SeamEnds> relaxEnds;  // relax's scratch, kept to spare an allocation per call

    double relax(int p) {
        // Weighted Procrustes of p's sewn points onto their partners, from the seams'
        // moments: Σ w a bᵀ = W e_p e_qᵀ + R_p M R_qᵀ per seam (the centred parts).
        double W = 0.0;
        Eigen::Vector2d bp = Eigen::Vector2d::Zero(), bn = Eigen::Vector2d::Zero();
        relaxEnds.clear();
        for (int k : patchSeams[p]) {
            if (!seamOn(k)) continue;
            const int q = g.seams[k].a == p ? g.seams[k].b : g.seams[k].a;
            Eigen::Vector2d own, other;
            Eigen::Matrix2d M;
            sideOf(k, p, own, other, M);
            const double w = moments[k].W;
            const SeamEnds e{w, R[p] * own + c[p], R[q] * other + c[q], R[p] * M * R[q].transpose()};
            bp += w * e.mine;
            bn += w * e.theirs;
            W += w;
            relaxEnds.push_back(e);
        }
        if (!(W > 0.0)) return 0.0;
        bp /= W;
        bn /= W;
        Eigen::Matrix2d AB = Eigen::Matrix2d::Zero();
        for (const SeamEnds& e : relaxEnds)
            AB += e.W * (e.mine - bp) * (e.theirs - bn).transpose() + e.turned;
        const double sx = AB(0, 1) - AB(1, 0), sd = AB.trace();
        const double gamma = (sx == 0.0 && sd == 0.0) ? 0.0 : std::atan2(sx, sd);
        const double tn = clampRotation(p, theta[p] + gamma);
        const double g2 = tn - theta[p];
        const Eigen::Vector2d cn = rot(g2) * (c[p] - bp) + bn;
        double moved = 0.0;
        const Eigen::Matrix2d Rold = R[p], Rnew = rot(tn);
        for (int s : incident[p]) {
            if (!active[s]) continue;
            const bool aSide = g.springs[s].a == p;
            const Eigen::Vector2d t = aSide ? tA[s] : tB[s];
            moved = std::max(moved, (Rnew * t + cn - (Rold * t + c[p])).norm());
        }
        setTheta(p, tn);
        c[p] = cn;
        ++relaxations;
        return moved;
    }

    /// Priority-queue relaxation (§5.4) starting from the patches in `seeds`.
    /// Returns whether the queue ran empty (every patch settled) within the budget.
    bool relaxQueue(const std::vector<int>& seeds, int budget) {
        if (stamp.size() != static_cast<std::size_t>(n)) stamp.assign(n, -1);
        std::vector<double> key(n, 0.0);
        std::set<std::pair<double, int>> queue;  // (-key, patch): most disturbed first, ties by index
        auto bump = [&](int q, double by) {
            if (key[q] > 0.0) queue.erase({-key[q], q});
            key[q] += by;
            queue.insert({-key[q], q});
        };
        for (int p : seeds) bump(p, 1e300);
        int steps = 0;
        while (!queue.empty() && steps < budget) {
            auto [k, p] = *queue.begin();
            queue.erase(queue.begin());
            key[p] = 0.0;
            if (-k < 1.0) continue;  // disturbed by less than the tolerance
            if (context && (steps & 255) == 0) context->throwIfCancelled();
            const double moved = relax(p);
            ++steps;
            if (!(moved > opt.relaxTolerance * size[p])) continue;
            ++stampNow;
            for (int s : incident[p]) {
                if (!active[s]) continue;
                const int q = g.springs[s].a == p ? g.springs[s].b : g.springs[s].a;
                if (stamp[q] == stampNow) continue;  // each neighbour once
                stamp[q] = stampNow;
                // In whole units of the tolerance, so that the symmetric patches of a
                // symmetric model tie exactly (then go by index) instead of by rounding.
                if (key[q] < 1e300) bump(q, std::round(moved / (opt.relaxTolerance * size[p])));
            }
        }
        return queue.empty();
    }
    std::vector<long> stamp;  // per patch: last relaxation that visited it as a neighbour
    long stampNow = 0;

    /// Patches joined to `seeds` by active springs.
    std::vector<int> componentOf(const std::vector<int>& seeds) const {
        std::vector<char> seen(n, 0);
        std::vector<int> out, stack(seeds);
        for (int p : seeds) seen[p] = 1;
        while (!stack.empty()) {
            const int p = stack.back();
            stack.pop_back();
            out.push_back(p);
            for (int s : incident[p]) {
                if (!active[s]) continue;
                const int q = g.springs[s].a == p ? g.springs[s].b : g.springs[s].a;
                if (!seen[q]) {
                    seen[q] = 1;
                    stack.push_back(q);
                }
            }
        }
        std::sort(out.begin(), out.end());
        return out;
    }

    /// Energy of the active springs touching `patches`, each once; `inside[q]` says
    /// whether q is one of them (a spring to a patch outside counts with it).
    /// Σ w |gap|² over the springs touching `patches`, each once. Summed per spring, not
    /// from the seams' moments: near convergence the line search compares energies
    /// whose difference is below the moments' cancellation error (a seam's energy there
    /// is the difference of two sums of order W·size²), and would stop Newton early.
    double energyOf(const std::vector<int>& patches, const std::vector<int>& inside) const {
        double e = 0.0;
        for (int p : patches)
            for (int s : incident[p]) {
                const Spring& sp = g.springs[s];
                if (active[s] && (sp.a == p || (sp.b == p && inside[sp.a] < 0)))
                    e += sp.weight * (end(s, true) - end(s, false)).squaredNorm();
            }
        return e;
    }

    std::vector<std::vector<int>> patchSeams;  // per patch: its seams (not self seams)
    std::vector<double> phi;                   // per seam a–b: the best θ_a − θ_b for its springs alone
    /// Per seam a–b, the weighted moments of its springs' local coordinates (x on a's
    /// side, y on b's): relaxation, Newton and the energy sum a seam in O(1) instead of
    /// over its springs. Centred (x' = x − x̄), so that an aligned seam's energy is not
    /// the difference of two large sums.
    struct SeamMoments {
        double W = 0.0, sxx = 0.0, syy = 0.0;  // Σ w, Σ w |x'|², Σ w |y'|²
        Eigen::Vector2d xbar = Eigen::Vector2d::Zero(), ybar = Eigen::Vector2d::Zero();
        Eigen::Matrix2d M = Eigen::Matrix2d::Zero();  // Σ w x' y'ᵀ
    };
    std::vector<SeamMoments> moments;

    bool seamOn(int k) const { return !g.seams[k].springs.empty() && active[g.seams[k].springs[0]]; }

    /// The relative rotation that best lays each seam's two sides onto each other
    /// (weighted Procrustes on the springs' local coordinates).
    void computeSeamRotations() {
        phi.assign(g.seams.size(), 0.0);
        moments.assign(g.seams.size(), SeamMoments{});
        for (std::size_t k = 0; k < g.seams.size(); ++k) {
            const Seam& sm = g.seams[k];
            if (sm.self || sm.springs.empty()) continue;
            Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
            double W = 0.0;
            auto sides = [&](int id, Eigen::Vector2d& xa, Eigen::Vector2d& xb) {
                const bool aIsA = g.springs[id].a == sm.a;
                xa = aIsA ? tA[id] : tB[id];
                xb = aIsA ? tB[id] : tA[id];
            };
            for (int id : sm.springs) {
                Eigen::Vector2d xa, xb;
                sides(id, xa, xb);
                ma += g.springs[id].weight * xa;
                mb += g.springs[id].weight * xb;
                W += g.springs[id].weight;
            }
            ma /= W;
            mb /= W;
            double sx = 0.0, sd = 0.0;
            SeamMoments& mo = moments[k];
            mo.W = W;
            mo.xbar = ma;
            mo.ybar = mb;
            for (int id : sm.springs) {
                Eigen::Vector2d xa, xb;
                sides(id, xa, xb);
                const double w = g.springs[id].weight;
                sx += w * cross2(xa - ma, xb - mb);
                sd += w * (xa - ma).dot(xb - mb);
                mo.sxx += w * (xa - ma).squaredNorm();
                mo.syy += w * (xb - mb).squaredNorm();
                mo.M += w * (xa - ma) * (xb - mb).transpose();
            }
            // R(θa) xa ≈ R(θb) xb + c  ⇔  R(θa − θb) lays xb onto xa... so θa − θb is the
            // angle ψ with R(ψ)(xa − ma) ≈ xb − mb (then R(θb)R(ψ) xa ≈ R(θb) xb).
            phi[k] = std::atan2(sx, sd);
        }
    }


    /// The start of §5.1 for one component: rotations propagated from its first
    /// patch along the maximum spanning tree of its sewn seams (clamped to each
    /// patch's α), then translations by one sparse linear solve.
    void start(const std::vector<int>& comp, bool aligned) {
        if (comp.empty()) return;
        std::vector<char> done(n, 0);
        const int root = comp.front();
        done[root] = 1;
        if (aligned) setTheta(root, clampRotation(root, theta0[root]));
        std::priority_queue<std::pair<double, int>> frontier;  // (weight, -seam)
        for (int k : patchSeams[root])
            if (seamOn(k)) frontier.push({weightKey[k], -k});
        while (!frontier.empty()) {
            const int k = -frontier.top().second;
            frontier.pop();
            const Seam& sm = g.seams[k];
            const bool aDone = done[sm.a];
            const int q = aDone ? sm.b : sm.a;
            if (done[q]) continue;
            setTheta(q, clampRotation(q, aDone ? theta[sm.a] - phi[k] : theta[sm.b] + phi[k]));
            done[q] = 1;
            for (int k2 : patchSeams[q])
                if (seamOn(k2)) frontier.push({weightKey[k2], -k2});
        }
        // Translations: minimise Σ w |R_a t_a + c_a − R_b t_b − c_b|² over the component.
        const int m = static_cast<int>(comp.size());
        std::vector<int> local(n, -1);
        for (int i = 0; i < m; ++i) local[comp[i]] = i;
        std::vector<Eigen::Triplet<double>> L;
        Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(m, 2);
        double maxDiag = 0.0;
        std::vector<double> diag(m, 0.0);
        for (int p : comp)
            for (int s : incident[p]) {
                const Spring& sp = g.springs[s];
                if (!active[s] || sp.a != p) continue;
                const int ia = local[sp.a], ib = local[sp.b];
                const double w = sp.weight;
                const Eigen::Vector2d r = R[sp.a] * tA[s] - R[sp.b] * tB[s];
                L.emplace_back(ia, ia, w);
                L.emplace_back(ib, ib, w);
                L.emplace_back(ia, ib, -w);
                L.emplace_back(ib, ia, -w);
                diag[ia] += w;
                diag[ib] += w;
                rhs.row(ia) -= w * r.transpose();
                rhs.row(ib) += w * r.transpose();
            }
        for (double d : diag) maxDiag = std::max(maxDiag, d);
        if (!(maxDiag > 0.0)) return;  // nothing sewn: the patch stays where it is
        // A tiny diagonal fixes the component's free translation (pulls its mean to its old place).
        const double mu = maxDiag * 1e-10;
        for (int i = 0; i < m; ++i) {
            L.emplace_back(i, i, mu);
            rhs.row(i) += mu * c[comp[i]].transpose();
        }
        Eigen::SparseMatrix<double> A(m, m);
        A.setFromTriplets(L.begin(), L.end());
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
        const Eigen::MatrixXd C = ldlt.solve(rhs);
        for (int i = 0; i < m; ++i) c[comp[i]] = C.row(i).transpose();
    }

    std::vector<int> localIndex;  // newtonRelax's scratch: per patch its index in the window, or -1
    std::vector<Eigen::Matrix<double, 6, 6>> blocks;  // newtonRelax: one per seam of the window
    std::vector<std::array<int, 2>> blockPatches;

    /// Gauss–Newton on the rigid motions (θ, c) of the patches of one component,
    /// rotations projected onto their bounds; stops when no sewn point moves more
    /// than the tolerance. The priority-queue relaxation alone converges slowly on
    /// frustrated charts (closed solids), where this takes a few steps.
    void newtonRelax(const std::vector<int>& patches, int maxIterations) {
        const int m = static_cast<int>(patches.size());
        if (m < 2) return;
        // Index of each patch in `patches` (-1 outside), kept as a member so that a small
        // window costs O(its size), not O(n), per call: segmentation calls this per cut.
        if (localIndex.size() != static_cast<std::size_t>(n)) localIndex.assign(n, -1);
        std::vector<int>& local = localIndex;
        for (int k = 0; k < m; ++k) local[patches[k]] = k;
        struct Reset {
            std::vector<int>& local;
            const std::vector<int>& patches;
            ~Reset() {
                for (int p : patches) local[p] = -1;
            }
        } reset{local, patches};
        double minSize = 1e300;
        for (int p : patches) minSize = std::min(minSize, size[p]);
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
        std::vector<double> thetaStart(m);
        std::vector<Eigen::Vector2d> cStart(m);
        for (int it = 0; it < maxIterations; ++it) {
            if (context) context->throwIfCancelled();
            // H summed per seam (one 6×6 block per patch pair), then assembled.
            std::vector<int> touched;
            Eigen::VectorXd grad = Eigen::VectorXd::Zero(3 * m);
            // Seams to patches outside `patches` hold those fixed (index -1). Per seam
            // a–b, with u = R_a x, v = R_b y, r = u − v + c_a − c_b and the Jacobian
            // columns θa, ca (2), θb, cb (2) = [u⊥, I, −v⊥, −I], Σ w JᵀJ and Σ w Jᵀr
            // follow from the seam's moments (exactly the sums over its springs).
            for (int p : patches)
                for (int k : patchSeams[p]) {
                    const Seam& sm = g.seams[k];
                    if (!seamOn(k) || !(sm.a == p || (sm.b == p && local[sm.a] < 0))) continue;
                    const int a = sm.a, b = sm.b;
                    const int ia = local[a] >= 0 ? 3 * local[a] : -1, ib = local[b] >= 0 ? 3 * local[b] : -1;
                    const SeamMoments& mo = moments[k];
                    const Eigen::Vector2d ua = R[a] * mo.xbar, vb = R[b] * mo.ybar;  // centroids, turned
                    const Eigen::Matrix2d N = R[a] * mo.M * R[b].transpose();
                    const double W = mo.W;
                    const double D = W * ua.dot(vb) + N.trace();                    // Σ w u·v
                    const double C = W * cross2(ua, vb) + (N(0, 1) - N(1, 0));      // Σ w u×v
                    const Eigen::Vector2d pu = W * Eigen::Vector2d(-ua.y(), ua.x());  // Σ w u⊥
                    const Eigen::Vector2d pv = W * Eigen::Vector2d(-vb.y(), vb.x());  // Σ w v⊥
                    const Eigen::Vector2d d = c[a] - c[b];
                    Eigen::Matrix<double, 6, 6> B = Eigen::Matrix<double, 6, 6>::Zero();
                    B(0, 0) = W * ua.squaredNorm() + mo.sxx;
                    B(3, 3) = W * vb.squaredNorm() + mo.syy;
                    B(0, 3) = B(3, 0) = -D;
                    B.block<1, 2>(0, 1) = pu.transpose();
                    B.block<1, 2>(0, 4) = -pu.transpose();
                    B.block<2, 1>(1, 3) = -pv;
                    B.block<1, 2>(3, 4) = pv.transpose();
                    B.block<2, 2>(1, 1) = W * Eigen::Matrix2d::Identity();
                    B.block<2, 2>(4, 4) = W * Eigen::Matrix2d::Identity();
                    B.block<2, 2>(1, 4) = -W * Eigen::Matrix2d::Identity();
                    const Eigen::Matrix<double, 6, 6> Bs = B.selfadjointView<Eigen::Upper>();
                    Eigen::Matrix<double, 6, 1> gr;
                    const Eigen::Vector2d gc = W * (ua - vb + d);
                    gr << -C + pu.dot(d), gc, C - pv.dot(d), -gc;
                    touched.push_back(k);
                    blocks.resize(touched.size());
                    blocks.back() = Bs;
                    blockPatches.resize(touched.size());
                    blockPatches.back() = {ia, ib};
                    if (ia >= 0) grad.segment<3>(ia) += gr.head<3>();
                    if (ib >= 0) grad.segment<3>(ib) += gr.tail<3>();
                }
            std::vector<Eigen::Triplet<double>> trip;
            trip.reserve(36 * touched.size() + 3 * m);
            double maxDiag[2] = {0.0, 0.0};  // rotation, translation
            for (std::size_t k = 0; k < touched.size(); ++k) {
                const auto& B = blocks[k];
                auto at = [](int base, int k) { return base < 0 ? -1 : base + k; };
                const int idx[6] = {at(blockPatches[k][0], 0), at(blockPatches[k][0], 1), at(blockPatches[k][0], 2),
                                    at(blockPatches[k][1], 0), at(blockPatches[k][1], 1), at(blockPatches[k][1], 2)};
                for (int x = 0; x < 6; ++x) {
                    if (idx[x] < 0) continue;  // a fixed patch's rows
                    maxDiag[x % 3 == 0 ? 0 : 1] = std::max(maxDiag[x % 3 == 0 ? 0 : 1], B(x, x));
                    for (int y = 0; y < 6; ++y)  // zeros too: the same pattern every iteration
                        if (idx[y] >= 0) trip.emplace_back(idx[x], idx[y], B(x, y));
                }
            }
            // A tiny diagonal fixes the free motion of the whole component. Rotation and
            // translation rows scale differently with the model's size (length² and 1 per
            // spring weight), so each is damped relative to its own kind: the same steps
            // at any scale.
            for (int k = 0; k < 3 * m; ++k)
                trip.emplace_back(k, k, 1e-10 * std::max(maxDiag[k % 3 == 0 ? 0 : 1], 1e-300));
            Eigen::SparseMatrix<double> H(3 * m, 3 * m);
            H.setFromTriplets(trip.begin(), trip.end());
            // The pattern is the same in every iteration: order it once.
            if (it == 0) ldlt.analyzePattern(H);
            ldlt.factorize(H);
            if (ldlt.info() != Eigen::Success) return;
            const Eigen::VectorXd step = -ldlt.solve(grad);
            for (int k = 0; k < m; ++k) {
                thetaStart[k] = theta[patches[k]];
                cStart[k] = c[patches[k]];
            }
            const double e0 = energyOf(patches, local);
            double scale = 1.0, moved = 0.0, e = e0;
            for (int tries = 0; tries < 8; ++tries, scale *= 0.5) {
                for (int k = 0; k < m; ++k) {
                    const int p = patches[k];
                    setTheta(p, clampRotation(p, thetaStart[k] + scale * step[3 * k]));
                    c[p] = cStart[k] + scale * Eigen::Vector2d(step[3 * k + 1], step[3 * k + 2]);
                }
                e = energyOf(patches, local);
                if (e <= e0) break;
            }
            if (e > e0) {  // no descent: keep what we had
                for (int k = 0; k < m; ++k) {
                    setTheta(patches[k], thetaStart[k]);
                    c[patches[k]] = cStart[k];
                }
                return;
            }
            for (int k = 0; k < m; ++k) {
                const int p = patches[k];
                moved = std::max(moved, (std::abs(theta[p] - thetaStart[k]) * size[p] + (c[p] - cStart[k]).norm()));
            }
            ++relaxations;
            if (moved < opt.relaxTolerance * minSize) return;
        }
    }
};

}  // namespace

}  // namespace nurbs_atlas::detail

namespace nurbs_atlas {

using detail::kPi;

Eigen::Vector2d mainTextureDirection(const Patch& patch, const TextureSurface& texture,
                                     const Eigen::Vector3d& direction, Strictness strictness, double& alpha) {
    alpha = 1e300;
    if (strictness == Strictness::None || direction.norm() == 0.0) return Eigen::Vector2d::Zero();
    const Eigen::Vector3d D = direction.normalized();
    const NurbsSurface& s = patch.surface;
    const auto du = s.domainU(), dv = s.domainV();
    const auto polys = patch.isTrimmed() ? trimPolygons(patch, 8) : std::vector<std::vector<Eigen::Vector2d>>{};
    const int N = 24;
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    double area = 0.0;
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
            const double u = du[0] + (du[1] - du[0]) * (i + 0.5) / N, v = dv[0] + (dv[1] - dv[0]) * (j + 0.5) / N;
            if (patch.isTrimmed() && !insideTrim(polys, {u, v})) continue;
            const SurfacePoint p = s.evaluate(u, v, 1);
            const Eigen::Vector3d nrm = p.du.cross(p.dv);
            const double dA = nrm.norm();
            if (!(dA > 0.0)) continue;
            const Eigen::Vector3d tan = D - D.dot(nrm / dA) * (nrm / dA);
            area += dA;
            if (tan.norm() < 1e-12) continue;
            Eigen::Matrix<double, 3, 2> JS;
            JS << p.du, p.dv;
            const Eigen::Vector2d w = (JS.transpose() * JS).ldlt().solve(JS.transpose() * tan);
            const auto tp = texture.evaluate(u, v, 1);
            Eigen::Matrix2d JT;
            JT << tp.du, tp.dv;
            const Eigen::Vector2d m = JT * w;
            if (!(m.norm() > 0.0)) continue;
            const double len = strictness == Strictness::Strong ? 1.0 : tan.norm();
            d += dA * len * m.normalized();
        }
    if (!(area > 0.0)) {
        alpha = kPi;
        return Eigen::Vector2d::Zero();
    }
    alpha = 2.0 * std::acos(std::min(1.0, d.norm() / area));
    return d / area;
}

}  // namespace nurbs_atlas

namespace nurbs_atlas::detail {

RigidPlacement placePatches(const ChartInputs& in, const std::vector<TextureSurface>& textures,
                            const std::vector<int>& orientations, const Orientation& orientation,
                            ChartResult& out) {
    const Model& model = in.model;
    const SeamGraph& g = in.g;
    const ChartOptions& opt = in.opt;
    const int threads = in.threads;
    RunContext* context = in.context;
    const int n = static_cast<int>(model.patches.size());
    const std::vector<int>& flip = orientation.flip;
    Solver S(g, opt);
    S.context = context;
    S.n = n;
    S.local.resize(n);
    S.theta.assign(n, 0.0);
    S.R.assign(n, Eigen::Matrix2d::Identity());
    S.theta0.assign(n, 0.0);
    S.alpha.assign(n, 1e300);
    S.size.assign(n, 1.0);
    S.c.assign(n, Eigen::Vector2d::Zero());
    // 2. Mirror and alignment: each patch's main texture direction, the rotation that points
    // it along +V and the bound α on rotations away from it; its size.
    parallelFor(n, threads, context, [&](int p) {
        S.local[p] = transformed(textures[p], flip[p] < 0);
        PatchPlacement& pl = out.placements[p];
        pl.mirrored = flip[p] < 0;
        pl.orientation = orientations[p] * flip[p];
        double a;
        pl.mainDirection = mainTextureDirection(model.patches[p], S.local[p], opt.direction, opt.strictness, a);
        pl.alpha = a;
        pl.alignedRotation = pl.mainDirection.norm() > 0.0
                                 ? wrapAngle(kPi / 2 - std::atan2(pl.mainDirection.y(), pl.mainDirection.x()))
                                 : 0.0;
        Box2 box;
        for (int L = 0; L < static_cast<int>(g.boundaries[p].loops.size()); ++L)
            for (const auto& x : outlineLocal(g.boundaries[p], L, S.local[p])) box.add(x);
        pl.size = box.empty() ? 0.0 : (box.hi - box.lo).norm();
    });
    if (context) context->throwIfCancelled();
    for (int p = 0; p < n; ++p) {
        S.theta0[p] = out.placements[p].alignedRotation;
        S.alpha[p] = out.placements[p].alpha;
        S.size[p] = out.placements[p].size > 0.0 ? out.placements[p].size : 1.0;
    }
    const int nsp = static_cast<int>(g.springs.size());
    S.tA.resize(nsp);
    S.tB.resize(nsp);
    S.active.assign(nsp, 0);
    S.incident.assign(n, {});
    S.rows = springRows(g, S.local);
    for (int s = 0; s < nsp; ++s) {
        const Spring& sp = g.springs[s];
        S.tA[s] = S.rows.at(S.local[sp.a], s, true);
        S.tB[s] = S.rows.at(S.local[sp.b], s, false);
        S.active[s] = out.seamStates[sp.seam] == SeamState::Sewn;
        if (sp.a == sp.b) continue;  // a self seam: only the adjustment uses it
        S.incident[sp.a].push_back(s);
        S.incident[sp.b].push_back(s);
    }

    S.patchSeams = orientation.patchSeams;
    S.computeSeamRotations();

    // 3. Start (§5.1), per component of the sewn seams.
    {
        std::vector<char> done(n, 0);
        for (int p = 0; p < n; ++p) {
            if (done[p]) continue;
            const auto comp = S.componentOf({p});
            for (int q : comp) done[q] = 1;
            S.start(comp, true);
        }
    }
    // 4. Relaxation of everything once from the start.
    std::vector<int> all(n);
    for (int p = 0; p < n; ++p) all[p] = p;
    const int budget = 20 * n + 100;
    S.relaxQueue(all, budget);
    {
        std::vector<char> done(n, 0);
        for (int p = 0; p < n; ++p) {
            if (done[p]) continue;
            const auto comp = S.componentOf({p});
            for (int q : comp) done[q] = 1;
            S.newtonRelax(comp, 30);
        }
    }

    return std::move(static_cast<RigidPlacement&>(S));
}

}  // namespace nurbs_atlas::detail
