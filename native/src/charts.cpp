#include "nurbs_atlas/charts.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <queue>
#include <set>
#include <tuple>

#include "nurbs_atlas/metrics.h"

#include "basis_row.h"
#include "charts/relax.h"
#include "polygon.h"
#include "union_find.h"

namespace nurbs_atlas {

const char* seamStateName(SeamState s) {
    switch (s) {
        case SeamState::Sewn: return "sewn";
        case SeamState::CutSegmentation: return "cut (deformation)";
        case SeamState::CutOverlap: return "cut (overlap)";
        case SeamState::CutOrientation: return "cut (orientation)";
        case SeamState::CutSelf: return "cut (self)";
        case SeamState::CutAdjustment: return "cut (adjustment)";
    }
    return "?";
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double kPi = 3.14159265358979323846;

double wrapAngle(double a) {
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0.0) a += 2.0 * kPi;
    return a - kPi;
}

Eigen::Matrix2d rot(double a) {
    Eigen::Matrix2d r;
    r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    return r;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

TextureSurface transformed(const TextureSurface& t, bool mirror, double angle, const Eigen::Vector2d& c) {
    TextureSurface out = t;
    const Eigen::Matrix2d R = rot(angle);
    for (auto& p : out.points) {
        Eigen::Vector2d q = p;
        if (mirror) q.x() = -q.x();
        p = R * q + c;
    }
    return out;
}

/// Seam weights as keys for the spanning trees: in units of 1e-9 of the heaviest,
/// so that symmetric seams (equal up to rounding) tie exactly and go by index,
/// whatever the model's scale.
std::vector<double> seamWeightKeys(const SeamGraph& g) {
    double heaviest = 0.0;
    for (const Seam& s : g.seams) heaviest = std::max(heaviest, s.weight);
    std::vector<double> key(g.seams.size(), 0.0);
    if (!(heaviest > 0.0)) return key;
    for (std::size_t k = 0; k < g.seams.size(); ++k) key[k] = std::round(g.seams[k].weight / (1e-9 * heaviest));
    return key;
}

/// Working state of the chart solver.
struct Solver {
    Solver(const SeamGraph& graph, const ChartOptions& options)
        : g(graph), opt(options), weightKey(seamWeightKeys(graph)) {}
    const SeamGraph& g;
    const ChartOptions& opt;
    const std::vector<double> weightKey;  // per seam: seamWeightKeys()
    int n = 0;
    std::vector<TextureSurface> local;      // mirrored textures, before the rigid motion
    std::vector<Eigen::Vector2d> tA, tB;    // per spring: local texture coordinates of both ends
    std::vector<char> active;               // per spring: its seam is sewn
    std::vector<std::vector<int>> incident; // per patch: springs touching it
    std::vector<double> theta, theta0, alpha, size;
    std::vector<Eigen::Matrix2d> R;         // rot(theta), kept with it (rotations are evaluated per spring)
    std::vector<Eigen::Vector2d> c;
    int relaxations = 0;
    const RunContext* context = nullptr;  // cancellation, checked per relaxation step and Newton iteration

    void setTheta(int p, double t) {
        theta[p] = t;
        R[p] = rot(t);
    }

    Eigen::Vector2d end(int s, bool aSide) const {
        const Spring& sp = g.springs[s];
        const int p = aSide ? sp.a : sp.b;
        return R[p] * (aSide ? tA[s] : tB[s]) + c[p];
    }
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

std::vector<Eigen::Vector2d> outlineLocal(const PatchBoundary& b, int loop, const TextureSurface& t) {
    std::vector<Eigen::Vector2d> out;
    for (const auto& v : b.loops[loop].vertices) out.push_back(t.evaluatePoint(v.uv.x(), v.uv.y()));
    return out;
}

using detail::UnionFind;

// A trial adjustment (to see whether a chart can be closed without folds or
// overlaps) needs the shape of the deformation, not its last digits.
constexpr double kTrialTolerance = 1e-6;
/// Relative difference of two seam ranks below which they count as equal (see the growing order).
constexpr double kRankTie = 1e-5;
constexpr int kTrialRounds = 10;
/// How many sewn seams around the seams a growing trial sews its relaxation reaches.
constexpr std::size_t kWindow = 2;
/// The share of a patch's surface area that sewing may put outside the tolerance (paper
/// Fig. 7: most of the atlas inside the threshold; here every patch keeps 95 % of its area
/// inside, besides what its own flattening already leaves outside).
constexpr double kOutsideShare = 0.05;
/// A patch whose own flattening leaves more than kOutsideShare outside the tolerance joins a
/// chart only where at most this much more of its area ends outside it, and outside the
/// level its own flattening keeps on all but kOutsideShare of its area.
constexpr double kBeyondSlack = 0.01;
/// Where the fold check's samples show a map this near a fold (2Γγ / (Γ² + γ²), 1 for a
/// conformal map; 0.5 is an angle distortion of 3.7), fold-overs are counted with the
/// reported quadrature too.
constexpr double kNearFold = 0.5;

// The least-squares system of one patch's adjustment: rows at its sewn points and
// across its self seam, factorised once. It depends on the patch's basis and on
// which of its springs are sewn only, so it is cached across adjustments.
struct AdjustRows {
    std::vector<int> key;                    // the sewn incident springs it was built for
    std::vector<std::pair<int, bool>> sewn;  // (spring, this patch is side A)
    std::vector<int> self;                   // self-seam springs: both sides move alike
    Eigen::SparseMatrix<double> B;
    std::unique_ptr<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>> ldlt;
    bool ok = false;
    bool built = false;
};

struct AdjustContext {
    const Model& model;
    const SeamGraph& g;
    const ChartOptions& opt;
    int threads;
    RunContext* context;
    std::vector<AdjustRows>* cache;                  // per patch
    const std::vector<std::vector<int>>* incidentOf;  // per patch: its springs (both sides)
    const std::vector<std::vector<int>>* selfOf;      // per patch: its self-seam springs
};

struct Adjusted {
    int rounds = 0;
    double gapBefore = 0.0, gapAfter = 0.0;  ///< largest sewn gap / size of its group
};

/// Per patch, loop and segment: the (u,v) of the other sides' spring ends that lie on
/// it, in order along it. With them in, the outlines of two sewn patches have a vertex at
/// every spring point of their seam on both sides, so once the springs meet the two
/// polylines coincide there up to the sewn gap, not merely up to their chordal error.
using SpringPoints = std::vector<std::vector<std::vector<std::vector<Eigen::Vector2d>>>>;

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

/// The patch's trimmed outline in the space of texture `t`: its boundary vertices and the
/// spring points of the other sides (see SpringPoints).
detail::Region2 outlineRegion(const PatchBoundary& b, const TextureSurface& t,
                              const std::vector<std::vector<std::vector<Eigen::Vector2d>>>& extra) {
    detail::Region2 r;
    for (std::size_t L = 0; L < b.loops.size(); ++L) {
        detail::Loop2 loop;
        const auto& vs = b.loops[L].vertices;
        for (std::size_t k = 0; k < vs.size(); ++k) {
            loop.push_back(t.evaluatePoint(vs[k].uv.x(), vs[k].uv.y()));
            for (const auto& x : extra[L][k]) loop.push_back(t.evaluatePoint(x.x(), x.y()));
        }
        r.push_back(std::move(loop));
    }
    return r;
}

/// The diagonal of the control points' box of a group's textures (the textures lie inside it).
double groupSizeOf(const std::vector<TextureSurface>& textures, const std::vector<int>& group) {
    detail::Box2 b;
    for (int p : group)
        for (const auto& x : textures[p].points) b.add(x);
    return b.empty() ? 1.0 : std::max((b.hi - b.lo).norm(), 1e-300);
}

/// The widest gap between the two ends of the given springs in `textures`, over `size`.
double sewnGap(const SeamGraph& g, const std::vector<TextureSurface>& textures, const std::vector<int>& springs,
               double size) {
    double worst = 0.0;
    for (int s : springs) {
        const Spring& sp = g.springs[s];
        const Eigen::Vector2d a = textures[sp.a].evaluatePoint(sp.uvA.x(), sp.uvA.y());
        const Eigen::Vector2d b = textures[sp.b].evaluatePoint(sp.uvB.x(), sp.uvB.y());
        worst = std::max(worst, (a - b).norm() / size);
    }
    return worst;
}

/// §5.7: moves the control points of the patches in `groups` by least squares so
/// that both ends of every active spring meet at their centre, repeated until the
/// gaps are below the tolerance. `groups` are components of the active springs (charts),
/// or parts of them; they restart from `start`, the other patches' textures are left as
/// they are, and a spring to one of those closes onto its fixed end. Gaps are measured
/// relative to the size of a patch's group.
Adjusted adjustTextures(const AdjustContext& ac, const std::vector<char>& active,
                        const std::vector<TextureSurface>& start, const std::vector<std::vector<int>>& groups,
                        double tolerance, int maxRounds, std::vector<TextureSurface>& textures) {
    const SeamGraph& g = ac.g;
    const ChartOptions& opt = ac.opt;
    const int n = static_cast<int>(start.size());
    Adjusted out;
    std::vector<int> members;  // only the patches of `groups` move
    std::vector<char> moves(n, 0);
    for (const auto& grp : groups)
        for (int p : grp) {
            members.push_back(p);
            moves[p] = 1;
            textures[p] = start[p];
        }
    // Per group: its active springs. Groups share no sewn spring (a chart is a component of
    // the sewn seams), so each iterates until its own gap is within the tolerance: one
    // slow chart does not keep thousands of converged ones iterating.
    const int ng = static_cast<int>(groups.size());
    std::vector<std::vector<int>> sewn(ng);
    for (int k = 0; k < ng; ++k)
        for (int p : groups[k])
            for (int s : (*ac.incidentOf)[p])
                if (active[s] && (g.springs[s].a == p || !moves[g.springs[s].a])) sewn[k].push_back(s);
    std::vector<double> groupSize(ng), groupGap(ng, 0.0);
    for (int k = 0; k < ng; ++k) groupSize[k] = groupSizeOf(start, groups[k]);
    auto measureGaps = [&](const std::vector<int>& which) {
        parallelFor(static_cast<int>(which.size()), ac.threads, ac.context, [&](int i) {
            const int k = which[i];
            groupGap[k] = sewnGap(g, textures, sewn[k], groupSize[k]);
        });
    };
    std::vector<int> all(ng);
    for (int k = 0; k < ng; ++k) all[k] = k;
    measureGaps(all);
    out.gapBefore = ng ? *std::max_element(groupGap.begin(), groupGap.end()) : 0.0;
    // Per patch: rows at its sewn points only (METHOD.md §5.7); the rest of the net follows
    // through the smoothness rows. Pinning the free boundary instead makes the displacement
    // jump at the corners where a sewn edge meets a free one, and the control net overshoots
    // into fold-overs (teapot patch 6: L2 1.0001 → 1.94).
    std::vector<std::vector<int>> incident(n);
    for (int p : members)
        for (int s : (*ac.incidentOf)[p])
            if (active[s]) incident[p].push_back(s);
    const std::vector<std::vector<int>>& selfSprings = *ac.selfOf;
    std::vector<AdjustRows>& rows = *ac.cache;
    parallelFor(static_cast<int>(members.size()), ac.threads, ac.context, [&](int i) {
        const int p = members[i];
        AdjustRows& R = rows[p];
        if (R.built && R.key == incident[p]) return;  // the same sewn springs: reuse
        R.built = true;
        R.ok = false;
        R.key = incident[p];
        R.sewn.clear();
        R.self.clear();
        for (int s : incident[p]) R.sewn.emplace_back(s, g.springs[s].a == p);
        if (R.sewn.empty()) return;
        R.self = selfSprings[p];
        const TextureSurface& T = start[p];
        const int ms = static_cast<int>(R.sewn.size()), m = ms + static_cast<int>(R.self.size());
        const int nc = T.countU * T.countV;
        std::vector<Eigen::Triplet<double>> trip;
        std::vector<std::pair<int, double>> row;
        for (int r = 0; r < ms; ++r) {
            const Spring& sp = g.springs[R.sewn[r].first];
            const Eigen::Vector2d uv = R.sewn[r].second ? sp.uvA : sp.uvB;
            detail::rationalBasisRow(T, uv.x(), uv.y(), row);
            for (const auto& [col, v] : row) trip.emplace_back(r, col, v);
        }
        // Rows Δ(uvA) − Δ(uvB) = 0 across a self seam.
        for (int r = ms; r < m; ++r) {
            const Spring& sp = g.springs[R.self[r - ms]];
            detail::rationalBasisRow(T, sp.uvA.x(), sp.uvA.y(), row);
            for (const auto& [col, v] : row) trip.emplace_back(r, col, v);
            detail::rationalBasisRow(T, sp.uvB.x(), sp.uvB.y(), row);
            for (const auto& [col, v] : row) trip.emplace_back(r, col, -v);
        }
        R.B.resize(m, nc);
        R.B.setFromTriplets(trip.begin(), trip.end());
        Eigen::SparseMatrix<double> A = (R.B.transpose() * R.B).pruned();
        double meanDiag = 0.0;
        for (int k = 0; k < nc; ++k) meanDiag += A.coeff(k, k);
        meanDiag = std::max(meanDiag / nc, 1e-300);
        const Eigen::SparseMatrix<double> D = detail::differenceMatrix(T);
        A += (opt.adjustSmoothness * opt.adjustSmoothness * meanDiag) * Eigen::SparseMatrix<double>(D.transpose() * D);
        // A pole must move as one point, or the map tears open there.
        const Eigen::SparseMatrix<double> Tie =
            detail::tieMatrix(T.countU, T.countV, detail::collapsedEdges(ac.model.patches[p].surface));
        if (Tie.rows() > 0) A += (1e4 * meanDiag) * Eigen::SparseMatrix<double>(Tie.transpose() * Tie);
        R.ldlt = std::make_unique<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>>(A);
        R.ok = R.ldlt->info() == Eigen::Success;
    });
    std::vector<Eigen::MatrixXd> change(n);
    for (;;) {
        std::vector<int> open, moving;  // groups still above the tolerance, and their patches
        for (int k = 0; k < ng; ++k)
            if (groupGap[k] > tolerance) {
                open.push_back(k);
                moving.insert(moving.end(), groups[k].begin(), groups[k].end());
            }
        if (open.empty() || out.rounds >= maxRounds) break;
        // Jacobi: every patch's change from the same current textures, then applied.
        parallelFor(static_cast<int>(moving.size()), ac.threads, ac.context, [&](int i) {
            const int p = moving[i];
            AdjustRows& R = rows[p];
            change[p].resize(0, 0);
            if (!R.ok) return;
            const int m = static_cast<int>(R.B.rows());
            Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(m, 2);
            for (int r = 0; r < static_cast<int>(R.sewn.size()); ++r) {
                const Spring& sp = g.springs[R.sewn[r].first];
                const Eigen::Vector2d a = textures[sp.a].evaluatePoint(sp.uvA.x(), sp.uvA.y());
                const Eigen::Vector2d b = textures[sp.b].evaluatePoint(sp.uvB.x(), sp.uvB.y());
                // To the spring's centre, or to its other end where that patch holds still.
                const bool mine = R.sewn[r].second;
                const Eigen::Vector2d target = moves[mine ? sp.b : sp.a] ? Eigen::Vector2d(0.5 * (a + b)) : (mine ? b : a);
                delta.row(r) = (target - (mine ? a : b)).transpose();
            }
            change[p] = R.ldlt->solve(Eigen::MatrixXd(R.B.transpose() * delta));
        });
        if (ac.context) ac.context->throwIfCancelled();
        for (int p : moving)
            for (int k = 0; k < static_cast<int>(change[p].rows()); ++k) textures[p].points[k] += change[p].row(k).transpose();
        ++out.rounds;
        measureGaps(open);
    }
    out.gapAfter = ng ? *std::max_element(groupGap.begin(), groupGap.end()) : 0.0;
    return out;
}

struct PatchHealth {
    long foldovers = 0;
    double outside = 0.0;  ///< share of the patch's surface area outside the tolerance
    /// The least of 2Γγ / (Γ² + γ²) over the samples (Γ ≥ γ the singular values of the map
    /// from texture to surface; 1 where it is conformal, 0 at a fold): how near the texture
    /// comes to folding between the samples.
    double nearestFold = 1.0;
    double outside2 = 0.0;  ///< the share outside the second tolerance t2
    double within95 = 0.0;  ///< the smallest tolerance all but kOutsideShare of the area keeps
};

/// How far the map from texture to surface at one sample is from an isometry, as the
/// smallest tolerance t it keeps: area σ = Γγ within [1/(1+t), 1+t] and angle Γ/γ within
/// 1+t (Γ ≥ γ its singular values). Infinite where it folds or degenerates.
double deviation(const Eigen::Matrix<double, 3, 2>& JS, const Eigen::Matrix2d& JT) {
    const double det = JT.determinant();
    if (!(std::abs(det) > 0.0)) return std::numeric_limits<double>::infinity();
    const Eigen::Matrix<double, 3, 2> J = JS * JT.inverse();
    const Eigen::Matrix2d G = J.transpose() * J;  // eigenvalues Γ², γ²
    const double tr = G.trace(), d = std::max(G.determinant(), 0.0);
    const double disc = std::sqrt(std::max(0.25 * tr * tr - d, 0.0));
    const double big2 = 0.5 * tr + disc, small2 = std::max(0.5 * tr - disc, 0.0);
    if (!(small2 > 0.0)) return std::numeric_limits<double>::infinity();
    const double sigma = std::sqrt(big2 * small2), angle = std::sqrt(big2 / small2);
    return std::max({sigma, 1.0 / sigma, angle}) - 1.0;
}

/// Fold-overs of a texture and the share of the patch's area outside the tolerance t
/// (a quick check on a fixed set of samples, not the reported metric).
PatchHealth patchHealth(const Patch& patch, const TextureSurface& texture, int orientation, double t,
                        double t2 = 0.0) {
    const NurbsSurface& s = patch.surface;
    const auto polys = patch.isTrimmed() ? trimPolygons(patch, 8) : std::vector<std::vector<Eigen::Vector2d>>{};
    // Over the trim's box (a trimmed face may keep a small part of its domain).
    const auto [du, dv] = keptDomain(patch, polys);
    // Fold-overs: 12 cell centres per direction, two lines just inside the border, where the
    // adjustment moves the net most (a fold often sits in a corner), and the middle of
    // every knot span of the texture (a long strip of many spans can fold between the 12),
    // at most 24 of those. The share outside the tolerance: the 12 × 12 cell centres,
    // weighted by their surface area.
    auto params = [&](const std::array<double, 2>& d, const std::vector<double>& knots) {
        std::vector<std::pair<double, bool>> ts = {{0.002, false}, {0.02, false}, {0.98, false}, {0.998, false}};
        for (int k = 0; k < 12; ++k) ts.push_back({(k + 0.5) / 12, true});
        for (auto& x : ts) x.first = d[0] + (d[1] - d[0]) * x.first;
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
        return ts;
    };
    const auto us = params(du, texture.knotsU), vs = params(dv, texture.knotsV);
    PatchHealth out;
    double all = 0.0, bad = 0.0, bad2 = 0.0;
    std::vector<std::pair<double, double>> devs;  // (deviation, area) per cell
    for (const auto& [v, vCell] : vs)
        for (const auto& [u, uCell] : us) {
            if (patch.isTrimmed() && !insideTrim(polys, {u, v})) continue;
            const SurfacePoint p = s.evaluate(u, v, 1);
            const auto tx = texture.evaluate(u, v, 1);
            Eigen::Matrix<double, 3, 2> JS;
            JS << p.du, p.dv;
            Eigen::Matrix2d JT;
            JT << tx.du, tx.dv;
            const double dA = p.du.cross(p.dv).norm();
            if (!(dA > 0.0)) continue;
            const double det = JT.determinant() * orientation;
            if (!(det > 0.0)) ++out.foldovers;
            if (det > 0.0) {
                // 2Γγ / (Γ² + γ²) of the map from texture to surface, from G = JᵀJ.
                const Eigen::Matrix<double, 3, 2> J = JS * JT.inverse();
                const Eigen::Matrix2d G = J.transpose() * J;
                out.nearestFold = std::min(out.nearestFold, 2.0 * std::sqrt(std::max(G.determinant(), 0.0)) / G.trace());
            } else {
                out.nearestFold = 0.0;
            }
            if (!(uCell && vCell)) continue;
            all += dA;
            const double dev = det > 0.0 ? deviation(JS, JT) : std::numeric_limits<double>::infinity();
            if (!(dev <= t)) bad += dA;
            if (!(dev <= t2)) bad2 += dA;
            devs.emplace_back(dev, dA);
        }
    out.outside = all > 0.0 ? bad / all : 0.0;
    out.outside2 = all > 0.0 ? bad2 / all : 0.0;
    std::sort(devs.begin(), devs.end());
    double kept = 0.0;
    for (const auto& [dev, dA] : devs) {
        out.within95 = dev;
        kept += dA;
        if (kept >= (1.0 - kOutsideShare) * all) break;
    }

    return out;
}

}  // namespace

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

ChartResult buildCharts(const Model& model, const std::vector<TextureSurface>& textures,
                        const std::vector<int>& orientations, const SeamGraph& g, const ChartOptions& opt,
                        RunContext* context) {
    const int n = static_cast<int>(model.patches.size());
    if (static_cast<int>(textures.size()) != n || static_cast<int>(orientations.size()) != n ||
        static_cast<int>(g.boundaries.size()) != n)
        throw InvalidInput({Problem{-1, "", "textures/orientations/seams",
                                    "one entry per patch (" + std::to_string(n) + ")",
                                    std::to_string(textures.size()) + "/" + std::to_string(orientations.size()) +
                                        "/" + std::to_string(g.boundaries.size())}});
    const int threads = context ? context->threads() : 0;
    auto t0 = Clock::now();
    ChartResult out;
    out.placements.resize(n);
    const int ns = static_cast<int>(g.seams.size());
    out.seamStates.assign(ns, SeamState::Sewn);
    out.sewOrder.assign(ns, -1);
    for (int s = 0; s < ns; ++s)
        if (g.seams[s].self) out.seamStates[s] = SeamState::CutSelf;

    // 1. Orientation: a Prim walk over the heaviest seams; each patch's flip follows its parent's.
    const std::vector<double> weightKey = seamWeightKeys(g);
    std::vector<int> flip(n, 0);  // 0 unknown, ±1
    std::vector<std::vector<int>> patchSeams(n);
    for (int s = 0; s < ns; ++s)
        if (!g.seams[s].self) {
            patchSeams[g.seams[s].a].push_back(s);
            patchSeams[g.seams[s].b].push_back(s);
        }
    std::vector<int> component(n, -1);
    std::vector<int> treeParentSeam(n, -1), order;
    for (int root = 0; root < n; ++root) {
        if (flip[root]) continue;
        flip[root] = 1;
        component[root] = root;
        order.push_back(root);
        std::priority_queue<std::pair<double, int>> frontier;  // (weight, -seam): heaviest, then lowest index
        for (int s : patchSeams[root]) frontier.push({weightKey[s], -s});
        while (!frontier.empty()) {
            const int s = -frontier.top().second;
            frontier.pop();
            const Seam& sm = g.seams[s];
            const int q = flip[sm.a] ? sm.b : sm.a, p = q == sm.a ? sm.b : sm.a;
            if (flip[q]) continue;
            // Consistent when o_p·o_q·relative = +1 with o = orientation × flip.
            flip[q] = orientations[p] * flip[p] * orientations[q] * sm.relativeOrientation;
            component[q] = root;
            treeParentSeam[q] = s;
            order.push_back(q);
            for (int s2 : patchSeams[q]) frontier.push({weightKey[s2], -s2});
        }
    }
    // Keep the majority (by area) of each component unflipped: the file's orientation wins.
    {
        std::map<int, double> flipped, all;
        std::vector<double> area(n, 0.0);
        for (int p = 0; p < n; ++p) {
            double A = 0.0;
            for (int L = 0; L < static_cast<int>(g.boundaries[p].loops.size()); ++L) {
                const auto& loop = g.boundaries[p].loops[L];
                // 3D area is not needed exactly: the perimeter² is a fine proxy for the vote.
                for (const auto& v : loop.vertices) A += v.length;
            }
            area[p] = A * A;
            all[component[p]] += area[p];
            if (flip[p] < 0) flipped[component[p]] += area[p];
        }
        for (int p = 0; p < n; ++p)
            if (flipped[component[p]] > 0.5 * all[component[p]]) flip[p] = -flip[p];
    }
    for (int s = 0; s < ns; ++s) {
        const Seam& sm = g.seams[s];
        if (sm.self) continue;
        if (orientations[sm.a] * flip[sm.a] * orientations[sm.b] * flip[sm.b] * sm.relativeOrientation != 1) {
            out.seamStates[s] = SeamState::CutOrientation;
            ++out.stats.orientationCuts;
        }
    }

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
    std::vector<std::vector<std::vector<Eigen::Vector2d>>> outlines(n);  // per patch, per loop, local
    parallelFor(n, threads, context, [&](int p) {
        S.local[p] = transformed(textures[p], flip[p] < 0, 0.0, Eigen::Vector2d::Zero());
        PatchPlacement& pl = out.placements[p];
        pl.mirrored = flip[p] < 0;
        pl.orientation = orientations[p] * flip[p];
        double a;
        pl.mainDirection = mainTextureDirection(model.patches[p], S.local[p], opt.direction, opt.strictness, a);
        pl.alpha = a;
        pl.alignedRotation = pl.mainDirection.norm() > 0.0
                                 ? wrapAngle(kPi / 2 - std::atan2(pl.mainDirection.y(), pl.mainDirection.x()))
                                 : 0.0;
        outlines[p].resize(g.boundaries[p].loops.size());
        detail::Box2 box;
        for (int L = 0; L < static_cast<int>(g.boundaries[p].loops.size()); ++L) {
            outlines[p][L] = outlineLocal(g.boundaries[p], L, S.local[p]);
            for (const auto& x : outlines[p][L]) box.add(x);
        }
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
    for (int s = 0; s < nsp; ++s) {
        const Spring& sp = g.springs[s];
        S.tA[s] = S.local[sp.a].evaluatePoint(sp.uvA.x(), sp.uvA.y());
        S.tB[s] = S.local[sp.b].evaluatePoint(sp.uvB.x(), sp.uvB.y());
        S.active[s] = out.seamStates[sp.seam] == SeamState::Sewn;
        if (sp.a == sp.b) continue;  // a self seam: only the adjustment uses it
        S.incident[sp.a].push_back(s);
        S.incident[sp.b].push_back(s);
    }
    auto seamActive = [&](int s) { return out.seamStates[s] == SeamState::Sewn; };

    S.patchSeams = patchSeams;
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
    out.stats.secondsPlacement = since(t0);
    if (context) context->throwIfCancelled();

    // 5. Segmentation.
    auto t1 = Clock::now();
    auto ratioOf = [&](int s) {
        const Spring& sp = g.springs[s];
        const double len = (S.end(s, true) - S.end(s, false)).norm();
        return len / (0.5 * (S.size[sp.a] + S.size[sp.b]));
    };
    // The order in which charts grow: a seam's largest spring length ratio in the rigid
    // relaxation of the whole model (§5.5), times the feature term 10^(1 − n·n) (×1 smooth,
    // ×10 a right angle, ×100 a fold-back), smallest first, so that the seams that deform
    // least are sewn first and sharp features last. The order does not depend on the
    // threshold.
    auto rankOf = [&](int s) { return ratioOf(s) * std::pow(10.0, 1.0 - g.springs[s].normalDot); };
    std::vector<double> rank(ns, 0.0);
    for (int k = 0; k < ns; ++k)
        if (out.seamStates[k] == SeamState::Sewn) {
            for (int id : g.seams[k].springs)
                if (S.active[id]) rank[k] = std::max(rank[k], rankOf(id));
            out.seamStates[k] = SeamState::CutSegmentation;
            for (int id : g.seams[k].springs) S.active[id] = 0;
        }
    std::vector<AdjustRows> adjustCache(n);
    std::vector<std::vector<int>> selfSprings(n);
    for (int k = 0; k < nsp; ++k)
        if (g.springs[k].a == g.springs[k].b) selfSprings[g.springs[k].a].push_back(k);
    const AdjustContext actx{model, g, opt, threads, context, &adjustCache, &S.incident, &selfSprings};
    // Outlines of two sewn patches have a vertex at every spring point of their seam on
    // both sides (SpringPoints), so along it they stray apart only by the gaps that are
    // left: the band within which two outlines count as one seam is twice the widest
    // sewn gap of the pair in the textures tested, and at least 1e-7 of the patches'
    // size (rounding). A band of the polylines' chordal error (4× the tolerance, as
    // before) hid the thin wedges where a fan of sewn patches around a corner adds up to
    // more than a full turn.
    const SpringPoints springPoints = springPointsOf(g);
    auto epsOf = [&](const std::vector<TextureSurface>& tex, int p, int q) {
        double gap = 0.0;
        for (int k : S.incident[p]) {
            const Spring& sp = g.springs[k];
            if (!S.active[k] || sp.a == sp.b || (sp.a != q && sp.b != q)) continue;
            gap = std::max(gap, (tex[sp.a].evaluatePoint(sp.uvA.x(), sp.uvA.y()) -
                                 tex[sp.b].evaluatePoint(sp.uvB.x(), sp.uvB.y())).norm());
        }
        return std::max(2.0 * gap, 1e-7 * std::max(g.patchSize[p], g.patchSize[q]));
    };
    // The charts as texture NURBS in chart space, as growing leaves them (every patch rigidly
    // placed to begin with; each trial relaxes what it sews, charts/relax.h).
    std::vector<TextureSurface> grown(n);
    std::vector<detail::RigidEnergy> energy(n);
    std::vector<int> placedOrientation(n);
    parallelFor(n, threads, context, [&](int p) {
        energy[p] = detail::rigidEnergy(model.patches[p], S.local[p], out.placements[p].orientation);
        placedOrientation[p] = out.placements[p].orientation;
        grown[p] = S.local[p];
        for (auto& x : grown[p].points) x = S.R[p] * x + S.c[p];
        out.placements[p].rotation = S.theta[p];
        out.placements[p].translation = S.c[p];
    });
    const detail::RotationBound bound{S.theta0, S.alpha};
    // The active springs of `patches`, each once; an end outside them is held fixed.
    auto springsOf = [&](const std::vector<int>& patches, const std::vector<char>& in) {
        std::vector<int> springs;
        for (int p : patches)
            for (int s : S.incident[p])
                if (S.active[s] && (g.springs[s].a == p || !in[g.springs[s].a])) springs.push_back(s);
        return springs;
    };
    auto components = [&]() {
        UnionFind comp(n);
        for (int k = 0; k < ns; ++k)
            if (seamActive(k)) comp.unite(g.seams[k].a, g.seams[k].b);
        std::vector<std::vector<int>> groups;
        std::map<int, int> index;
        for (int p = 0; p < n; ++p) {
            auto it = index.emplace(comp.find(p), static_cast<int>(groups.size())).first;
            if (it->second == static_cast<int>(groups.size())) groups.emplace_back();
            groups[it->second].push_back(p);
        }
        return groups;
    };
    // Every patch as flattened: its fold-overs, which sewing may not add to, and its share
    // outside the tolerance.
    std::vector<PatchHealth> healthy(n);
    parallelFor(n, threads, context, [&](int p) {
        healthy[p] = patchHealth(model.patches[p], S.local[p], out.placements[p].orientation, opt.threshold);
    });
    // Which patches of `groups` the textures fold (more than their own flattening does), or
    // deform beyond the tolerance on more than kOutsideShare of their area (the rest: 0).
    // Fold-overs are also counted by the quadrature the atlas reports (accumulateContinuous)
    // where the samples come near one (`folds`), so that no fold-over sewing adds gets past.
    std::vector<long> ownFolds(n, -1);  // per patch: of its own flattening by that quadrature, once needed
    auto exactFolds = [&](int p, const TextureSurface& t) {
        DistortionAccumulator acc;
        accumulateContinuous(model.patches[p], t, acc, 4, out.placements[p].orientation);
        return acc.finish().foldovers;
    };
    enum class Folds { Sampled, NearFold, Quadrature };
    auto brokenBy = [&](const std::vector<TextureSurface>& tex, const std::vector<std::vector<int>>& groups,
                        Folds folds) {
        std::vector<int> list;
        for (const auto& grp : groups)
            if (grp.size() > 1) list.insert(list.end(), grp.begin(), grp.end());
        std::vector<char> broken(n, 0);
        parallelFor(static_cast<int>(list.size()), threads, context, [&](int i) {
            const int p = list[i];
            const bool beyond = out.placements[p].beyondTolerance;
            const PatchHealth h = patchHealth(model.patches[p], tex[p], out.placements[p].orientation, opt.threshold,
                                              beyond ? healthy[p].within95 : 0.0);
            // A patch beyond the tolerance keeps both its share within it and its own 95 % level.
            broken[p] = h.foldovers > healthy[p].foldovers ||
                        (beyond ? h.outside > healthy[p].outside + kBeyondSlack || h.outside2 > kOutsideShare + kBeyondSlack
                                : h.outside > kOutsideShare);
            // The quadrature only where the samples come near a fold (2 det / |J|² below
            // kNearFold), and in the final check also where they show sewing pushing more of
            // the patch outside the tolerance: a patch that keeps its own flattening's shape
            // everywhere sampled does not fold between the samples.
            const bool near = h.nearestFold < kNearFold;
            if (!broken[p] && folds != Folds::Sampled &&
                (near || (folds == Folds::Quadrature && h.outside > healthy[p].outside))) {
                if (ownFolds[p] < 0) ownFolds[p] = exactFolds(p, S.local[p]);
                broken[p] = exactFolds(p, tex[p]) > ownFolds[p];
            }
        });
        return broken;
    };
    // A patch whose own flattening leaves more than kOutsideShare of its area outside the
    // tolerance cannot keep it in any chart: it is reported, and joins one only where that
    // leaves it as it was (kBeyondSlack).
    for (int p = 0; p < n; ++p) {
        out.placements[p].beyondTolerance = healthy[p].outside > kOutsideShare;
        out.stats.patchesBeyondTolerance += out.placements[p].beyondTolerance;
    }
    // Of the `candidates` (pairs of patches of one chart), those whose outlines overlap in
    // `tex`: the exact intersection area of the trimmed outlines, two outlines counting as
    // one seam within the band epsOf. Only the patches of the candidates are outlined.
    auto overlappingOf = [&](const std::vector<TextureSurface>& tex, const std::vector<std::pair<int, int>>& candidates) {
        std::vector<int> patches;
        for (const auto& [p, q] : candidates) patches.insert(patches.end(), {p, q});
        std::sort(patches.begin(), patches.end());
        patches.erase(std::unique(patches.begin(), patches.end()), patches.end());
        auto at = [&](int p) { return std::lower_bound(patches.begin(), patches.end(), p) - patches.begin(); };
        const int m = static_cast<int>(patches.size());
        std::vector<detail::Region2> region(m);
        std::vector<double> area(m);
        std::vector<detail::Box2> box(m);
        parallelFor(m, threads, context, [&](int i) {
            const int p = patches[i];
            region[i] = outlineRegion(g.boundaries[p], tex[p], springPoints[p]);
            area[i] = std::abs(detail::regionArea(region[i]));
            box[i] = detail::regionBox(region[i]);
        });
        std::vector<char> bad(candidates.size(), 0);
        parallelFor(static_cast<int>(candidates.size()), threads, context, [&](int k) {
            const auto [p, q] = candidates[k];
            const auto i = at(p), j = at(q);
            if (!box[i].overlaps(box[j])) return;
            bad[k] = detail::intersectionArea(region[i], region[j], epsOf(tex, p, q)) >
                     opt.overlapTolerance * std::min(area[i], area[j]);
        });
        std::vector<std::pair<int, int>> out;
        for (std::size_t k = 0; k < candidates.size(); ++k)
            if (bad[k]) out.push_back(candidates[k]);
        return out;
    };
    // The box of a texture's control points, which holds the texture.
    auto hullOf = [](const TextureSurface& t) {
        detail::Box2 b;
        for (const auto& x : t.points) b.add(x);
        return b;
    };
    // Pairs of one chart whose outlines overlap in `tex`; only the given charts are measured.
    auto overlapsAfter = [&](const std::vector<TextureSurface>& tex, const std::vector<std::vector<int>>& charts) {
        std::vector<std::pair<int, int>> pairs;
        for (const auto& ch : charts) {
            std::vector<detail::Box2> hull;
            for (int p : ch) hull.push_back(hullOf(tex[p]));
            for (std::size_t i = 0; i < ch.size(); ++i)
                for (std::size_t j = i + 1; j < ch.size(); ++j)
                    if (hull[i].overlaps(hull[j])) pairs.emplace_back(ch[i], ch[j]);
        }
        return overlappingOf(tex, pairs);
    };
    // Growing: every patch starts as a chart of its own, and the seams are sewn in the order
    // above where the two charts they join, relaxed as one (charts/relax.h), keep the
    // tolerance without fold-over or overlap. A seam whose charts are one already stays
    // a slit.
    {
        std::vector<int> order;
        for (int k = 0; k < ns; ++k)
            if (out.seamStates[k] == SeamState::CutSegmentation) order.push_back(k);
        // Ranks in units of kRankTie of the largest: symmetric seams (a mirrored part) differ
        // only by rounding and by the relaxation's tolerance, and must be tried in the same
        // order at any scale or position of the model.
        const double top = ns ? std::max(*std::max_element(rank.begin(), rank.end()), 1e-300) : 1.0;
        std::vector<long long> key(ns);
        for (int k = 0; k < ns; ++k) key[k] = std::llround(rank[k] / top / kRankTie);
        std::sort(order.begin(), order.end(), [&](int x, int y) { return key[x] != key[y] ? key[x] < key[y] : x < y; });
        for (std::size_t i = 0; i < order.size(); ++i) out.sewOrder[order[i]] = static_cast<int>(i);
        // Every patch its own chart; a chart is labelled by its lowest patch (members sorted).
        std::vector<int> compOf(n);
        std::vector<std::vector<int>> memberOf(n);
        for (int p = 0; p < n; ++p) {
            compOf[p] = p;
            memberOf[p] = {p};
        }
        // Whether a patch of the window, or of chart Y, overlaps another patch of `grp` (the
        // charts X and Y) in `tex` that the trial may have moved against it (the control
        // points' box of a texture holds it, so only pairs whose boxes meet are outlined).
        auto overlapsNear = [&](const std::vector<TextureSurface>& tex, const std::vector<int>& grp,
                                const std::vector<char>& window, int Y, bool yMoved) {
            const int m = static_cast<int>(grp.size());
            std::vector<detail::Box2> hull(m);
            for (int i = 0; i < m; ++i) hull[i] = hullOf(tex[grp[i]]);
            // The pairs the trial may have changed, each once: a window patch's with any other,
            // and (Y moved rigidly) Y's with X's: O(moved × chart), not O(chart²).
            std::vector<std::pair<int, int>> pairs;
            auto add = [&](int i, int j) {
                if (hull[i].overlaps(hull[j])) pairs.emplace_back(grp[i], grp[j]);
            };
            for (int i = 0; i < m; ++i) {
                const bool yi = compOf[grp[i]] == Y;
                if (!window[grp[i]] && !(yi && yMoved)) continue;
                for (int j = 0; j < m; ++j) {
                    if (j == i) continue;
                    const bool yj = compOf[grp[j]] == Y;
                    if (window[grp[i]]) {
                        if (!window[grp[j]] || j > i) add(i, j);
                    } else if (yMoved && yi && !yj && !window[grp[j]]) {
                        add(i, j);
                    }
                }
            }
            return !overlappingOf(tex, pairs).empty();
        };
        // Sews seam k between charts X and Y (X = Y: a slit) and keeps it where the merged
        // chart passes; otherwise everything is as it was. A trial relaxes only the patches
        // within kWindow sewn seams of the seam (the rest of both charts holds still), after
        // moving chart Y rigidly onto chart X along it; what it changes is checked:
        // the window's patches for the tolerance, and their outlines (and Y's) against the
        // whole chart for overlaps.
        std::vector<char> inWindow(n, 0);
        auto trySew = [&](int k, int X, int Y) {
            const Seam& sm = g.seams[k];
            ++out.stats.trials;
            std::vector<int> grp = memberOf[X];
            if (X != Y) {
                grp.insert(grp.end(), memberOf[Y].begin(), memberOf[Y].end());
                std::inplace_merge(grp.begin(), grp.begin() + static_cast<long>(memberOf[X].size()), grp.end());
            }
            // What the trial moves (Y's patches and the window), as it was.
            std::vector<std::pair<int, TextureSurface>> saved;
            if (X != Y)
                for (int p : memberOf[Y]) saved.emplace_back(p, grown[p]);
            out.seamStates[k] = SeamState::Sewn;
            for (int id : sm.springs) S.active[id] = 1;
            if (X != Y) {
                // The rigid motion of Y that best meets X at the seam's springs (a
                // translation only where the alignment bounds the patches' rotations).
                double W = 0.0;
                Eigen::Vector2d xs = Eigen::Vector2d::Zero(), ys = Eigen::Vector2d::Zero();
                std::vector<std::tuple<double, Eigen::Vector2d, Eigen::Vector2d>> pairs;
                for (int id : sm.springs) {
                    const Spring& sp = g.springs[id];
                    Eigen::Vector2d a = grown[sp.a].evaluatePoint(sp.uvA.x(), sp.uvA.y());
                    Eigen::Vector2d b = grown[sp.b].evaluatePoint(sp.uvB.x(), sp.uvB.y());
                    if (compOf[sp.a] == Y) std::swap(a, b);
                    pairs.emplace_back(sp.weight, a, b);
                    W += sp.weight;
                    xs += sp.weight * a;
                    ys += sp.weight * b;
                }
                if (W > 0.0) {
                    xs /= W;
                    ys /= W;
                    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
                    for (const auto& [w, a, b] : pairs) H += w * (b - ys) * (a - xs).transpose();
                    const bool free = opt.strictness == Strictness::None;
                    const double psi = free ? std::atan2(H(0, 1) - H(1, 0), H(0, 0) + H(1, 1)) : 0.0;
                    const Eigen::Matrix2d R = rot(psi);
                    for (int p : memberOf[Y])
                        for (auto& x : grown[p].points) x = R * (x - ys) + xs;
                }
            }
            std::vector<int> window = {sm.a, sm.b};
            inWindow[sm.a] = inWindow[sm.b] = 1;
            for (std::size_t at = 0, ring = 0; ring < kWindow; ++ring) {
                const std::size_t end = window.size();
                for (; at < end; ++at)
                    for (int s : S.incident[window[at]]) {
                        if (!S.active[s]) continue;
                        const int q = g.springs[s].a == window[at] ? g.springs[s].b : g.springs[s].a;
                        if (!inWindow[q]) {
                            inWindow[q] = 1;
                            window.push_back(q);
                        }
                    }
            }
            std::sort(window.begin(), window.end());
            for (int p : window)
                if (X == Y || compOf[p] != Y) saved.emplace_back(p, grown[p]);
            detail::relaxChart(g, window, springsOf(window, inWindow), energy, placedOrientation, bound,
                               detail::RelaxOptions{}, grown);
            adjustTextures(actx, S.active, grown, {window}, kTrialTolerance, kTrialRounds, grown);
            const std::vector<char> bad = brokenBy(grown, {window}, Folds::NearFold);
            bool ok = std::none_of(window.begin(), window.end(), [&](int p) { return bad[p] != 0; });
            if (ok && opt.removeOverlaps) ok = !overlapsNear(grown, grp, inWindow, Y, X != Y);
            for (int p : window) inWindow[p] = 0;
            if (ok) {
                for (int p : memberOf[Y]) compOf[p] = X;
                if (X != Y) memberOf[Y].clear();
                memberOf[X] = std::move(grp);
                return true;
            }
            out.seamStates[k] = SeamState::CutSegmentation;
            for (int id : sm.springs) S.active[id] = 0;
            for (auto& [p, t] : saved) grown[p] = std::move(t);
            return false;
        };
        // Charts join along one seam at a time, so that a chart is never closed around a
        // hole before it has taken in what it can (a chart may keep slits for a while); every
        // seam between two charts is tried in turn. Then the slits are sewn where their chart
        // keeps the tolerance closed.
        for (int k : order) {
            const int X = std::min(compOf[g.seams[k].a], compOf[g.seams[k].b]);
            const int Y = std::max(compOf[g.seams[k].a], compOf[g.seams[k].b]);
            if (X != Y) trySew(k, X, Y);
            if (context) context->throwIfCancelled();
        }
        for (int k : order) {
            const int X = compOf[g.seams[k].a];
            if (out.seamStates[k] != SeamState::CutSegmentation || X != compOf[g.seams[k].b]) continue;
            trySew(k, X, X);
            if (context) context->throwIfCancelled();
        }
    }
    const std::vector<std::vector<int>> groups = components();
    for (int k = 0; k < nsp; ++k)
        if (S.active[k]) {
            out.stats.longestRemainingRatio = std::max(out.stats.longestRemainingRatio, ratioOf(k));
            out.stats.longestRemaining = std::max(out.stats.longestRemaining, (S.end(k, true) - S.end(k, false)).norm());
        }
    for (int k = 0; k < ns; ++k) out.stats.cuts += out.seamStates[k] == SeamState::CutSegmentation;
    out.stats.relaxations = S.relaxations;
    out.stats.secondsSegmentation = since(t1);

    // 6. Overlap removal (§5.6). The paper tests outlines with the sewn points at their
    // spring centres; we test the outlines as growing left them, which are what the chart
    // looks like, so touching seams do not count as overlaps. Growing checked every join
    // already: this guards its result.
    auto t2 = Clock::now();
    std::vector<std::vector<int>> overlapsOf(n);
    if (opt.removeOverlaps)
        for (const auto& [p, q] : overlapsAfter(grown, groups)) {
            overlapsOf[p].push_back(q);
            overlapsOf[q].push_back(p);
        }
    // Greedy clustering: heaviest pair of charts first.
    std::vector<int> chartOf(n);
    std::vector<std::vector<int>> members(n);
    std::vector<std::map<int, double>> between(n);  // chart -> neighbour chart -> Σ weight
    for (int p = 0; p < n; ++p) {
        chartOf[p] = p;
        members[p] = {p};
    }
    for (int s = 0; s < ns; ++s)
        if (seamActive(s)) {
            between[g.seams[s].a][g.seams[s].b] += g.seams[s].weight;
            between[g.seams[s].b][g.seams[s].a] += g.seams[s].weight;
        }
    {
        struct Entry {
            double w;
            int x, y;
            bool operator<(const Entry& o) const {
                if (w != o.w) return w < o.w;
                if (x != o.x) return x > o.x;
                return y > o.y;
            }
        };
        std::priority_queue<Entry> pq;
        for (int x = 0; x < n; ++x)
            for (const auto& [y, w] : between[x])
                if (x < y) pq.push({w, x, y});
        std::set<std::pair<int, int>> refused;
        while (!pq.empty()) {
            const Entry e = pq.top();
            pq.pop();
            if (members[e.x].empty() || members[e.y].empty()) continue;  // merged away
            auto it = between[e.x].find(e.y);
            if (it == between[e.x].end() || it->second != e.w) continue;  // stale
            if (refused.count({e.x, e.y})) continue;
            bool clash = false;
            for (int p : members[e.x]) {
                for (int q : overlapsOf[p])
                    if (chartOf[q] == e.y) {
                        clash = true;
                        break;
                    }
                if (clash) break;
            }
            if (clash) {
                refused.insert({e.x, e.y});
                continue;
            }
            // Merge y into x.
            for (int q : members[e.y]) {
                chartOf[q] = e.x;
                members[e.x].push_back(q);
            }
            members[e.y].clear();
            between[e.x].erase(e.y);
            for (const auto& [z, w] : between[e.y]) {
                if (z == e.x) continue;
                between[z].erase(e.y);
                between[e.x][z] += w;
                between[z][e.x] = between[e.x][z];
                const int lo = std::min(e.x, z), hi = std::max(e.x, z);
                // A merged chart is a new pair: an earlier refusal no longer applies to it as a whole,
                // but the clash test above re-checks every patch pair, so re-queue.
                refused.erase({lo, hi});
                pq.push({between[e.x][z], lo, hi});
            }
            between[e.y].clear();
        }
    }
    for (int s = 0; s < ns; ++s)
        if (seamActive(s) && chartOf[g.seams[s].a] != chartOf[g.seams[s].b]) {
            out.seamStates[s] = SeamState::CutOverlap;
            ++out.stats.overlapCuts;
            for (int id : g.seams[s].springs) S.active[id] = 0;
        }
    // Charts are the components of the sewn seams (clustering merged along them only).
    auto makeCharts = [&]() {
        out.charts = components();
        for (std::size_t k = 0; k < out.charts.size(); ++k)
            for (int p : out.charts[k]) out.placements[p].chart = static_cast<int>(k);
    };
    makeCharts();
    out.stats.secondsOverlap = since(t2);
    if (context) context->throwIfCancelled();

    // 7. Adjustment (§5.7) of the charts as growing left them, with the final sewn seams.
    auto t3 = Clock::now();
    // Beyond the paper: where closing the last gaps folds a patch or overlaps two, the
    // chart keeps growing's textures, and where that fails too a seam is cut (the widest
    // rigid gap first) and the charts are adjusted again, so the adjustment never trades a
    // gap for a fold.
    std::vector<double> rigidGap(ns, 0.0);  // largest spring gap of each seam in the rigid placement
    for (int k = 0; k < nsp; ++k) {
        const Spring& sp = g.springs[k];
        if (sp.a == sp.b) continue;
        const double d = (S.end(k, true) - S.end(k, false)).norm();
        rigidGap[sp.seam] = std::max(rigidGap[sp.seam], d);
    }
    // The sewn seam of the given patches with the widest rigid gap, or -1.
    auto widestSeam = [&](std::initializer_list<int> patches) {
        int worst = -1;
        for (int p : patches)
            for (int k : patchSeams[p])
                if (seamActive(k) && (worst < 0 || rigidGap[k] > rigidGap[worst])) worst = k;
        return worst;
    };
    Adjusted fin;
    std::vector<std::pair<int, int>> overlapping;
    // Every chart is adjusted once; after a pass's cuts only the charts those cuts
    // split are adjusted and checked again (the others keep their textures: their
    // springs and start did not change). A 10,000-patch model needs several passes.
    out.textures.resize(n);
    std::vector<std::vector<int>> todo = out.charts;
    int passes = 0;
    // Patches of charts kept as growing left them: closing their last gaps folded or
    // overlapped something that growing's own check (its gaps closed within its window, to
    // kTrialTolerance) did not.
    std::vector<char> asGrown(n, 0);
    for (;;) {
        // Each chart from the textures growing left it, with the seams cut since.
        std::vector<std::vector<int>> adjust;
        for (const auto& ch : todo) {
            if (!asGrown[ch.front()]) adjust.push_back(ch);
            else
                for (int p : ch) out.textures[p] = grown[p];
        }
        const Adjusted pass = adjustTextures(actx, S.active, grown, adjust, opt.adjustTolerance, opt.adjustRounds, out.textures);
        if (passes++ == 0) fin = pass;
        fin.rounds = std::max(fin.rounds, pass.rounds);
        const std::vector<char> broken = brokenBy(out.textures, todo, Folds::Quadrature);
        overlapping = opt.removeOverlaps ? overlapsAfter(out.textures, todo) : std::vector<std::pair<int, int>>{};
        // Closing the gaps can still fold a patch, or overlap two (a fan of patches
        // around a curved pole cannot close): the chart is kept as growing left it, and
        // where that does not help either, the widest sewn seam there is cut.
        struct Candidate {
            int seam, p, q;  // the seam to cut, and the patches of the problem (q = p: a fold)
        };
        std::vector<Candidate> toCut;
        std::vector<char> retry(n, 0);
        auto keep = [&](int p) {
            if (asGrown[p]) return false;
            for (int q : out.charts[out.placements[p].chart]) asGrown[q] = retry[q] = 1;
            return true;
        };
        for (int p = 0; p < n; ++p)
            if (broken[p] && !retry[p] && !keep(p)) toCut.push_back({widestSeam({p}), p, p});
        for (const auto& [p, q] : overlapping)
            if (!retry[p] && !keep(p)) toCut.push_back({widestSeam({p, q}), p, q});
        // Widest first. One cut may resolve several problems, but only near it: a problem
        // whose patches are next to a cut of this pass waits for the next pass; one
        // elsewhere in the same chart is cut now (a 645-patch chart of the wavy sheet was
        // cut one seam per pass, each pass adjusting the whole chart again).
        std::sort(toCut.begin(), toCut.end(), [&](const Candidate& x, const Candidate& y) {
            if (x.seam < 0 || y.seam < 0) return x.seam > y.seam;
            if (rigidGap[x.seam] != rigidGap[y.seam]) return rigidGap[x.seam] > rigidGap[y.seam];
            return x.seam < y.seam;
        });
        bool cut = std::any_of(retry.begin(), retry.end(), [](char r) { return r != 0; });
        std::vector<char> touched(retry), near(n, 0);
        for (const Candidate& c : toCut) {
            const int k = c.seam;
            if (k < 0 || out.seamStates[k] != SeamState::Sewn || near[c.p] || near[c.q]) continue;
            out.seamStates[k] = SeamState::CutAdjustment;
            ++out.stats.adjustmentCuts;
            for (int id : g.seams[k].springs) S.active[id] = 0;
            touched[g.seams[k].a] = touched[g.seams[k].b] = 1;
            for (int x : {g.seams[k].a, g.seams[k].b}) {
                near[x] = 1;
                for (int j : patchSeams[x])
                    if (seamActive(j)) near[g.seams[j].a] = near[g.seams[j].b] = 1;
            }
            cut = true;
        }
        if (!cut) break;
        makeCharts();
        todo.clear();
        for (const auto& ch : out.charts)
            if (std::any_of(ch.begin(), ch.end(), [&](int p) { return touched[p] != 0; })) todo.push_back(ch);
    }
    if (passes > 1) {  // the largest sewn gap over every chart as it ended
        double worst = 0.0;
        for (const auto& ch : out.charts) {
            std::vector<int> springs;
            for (int p : ch)
                for (int sp : S.incident[p])
                    if (S.active[sp] && g.springs[sp].a == p) springs.push_back(sp);
            worst = std::max(worst, sewnGap(g, out.textures, springs, groupSizeOf(grown, ch)));
        }
        fin.gapAfter = worst;
    }
    out.stats.adjustRounds = fin.rounds;
    out.stats.maxGapBefore = fin.gapBefore;
    out.stats.maxGapAfter = fin.gapAfter;
    // Passes after the first checked only the charts they split; the figure is every chart's.
    if (passes > 1 && opt.removeOverlaps) overlapping = overlapsAfter(out.textures, out.charts);
    out.stats.overlapsWithinCharts = static_cast<int>(overlapping.size());
    out.stats.secondsAdjust = since(t3);
    return out;
}

}  // namespace nurbs_atlas
