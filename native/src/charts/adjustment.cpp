// Stage 7 of buildCharts, and the adjustment of texture control points it and growing
// share (§5.7, stages.h).
#include <algorithm>

#include "basis_row.h"
#include "charts/stages.h"

namespace nurbs_atlas::detail {
namespace {

/// The diagonal of the control points' box of a group's textures (the textures lie inside it).
double groupSizeOf(const std::vector<TextureSurface>& textures, const std::vector<int>& group) {
    Box2 b;
    for (int p : group)
        for (const auto& x : textures[p].points) b.add(x);
    return b.empty() ? 1.0 : std::max((b.hi - b.lo).norm(), 1e-300);
}

/// The widest gap between the two ends of the given springs in `textures`, over `size`.
double sewnGap(const SeamGraph& g, const SpringRows& rows, const std::vector<TextureSurface>& textures,
               const std::vector<int>& springs, double size) {
    double worst = 0.0;
    for (int s : springs) {
        const Spring& sp = g.springs[s];
        const Eigen::Vector2d a = rows.at(textures[sp.a], s, true);
        const Eigen::Vector2d b = rows.at(textures[sp.b], s, false);
        worst = std::max(worst, (a - b).norm() / size);
    }
    return worst;
}

}  // namespace

Adjusted adjustTextures(const AdjustContext& ac, const std::vector<char>& active,
                        const std::vector<TextureSurface>& start, const std::vector<std::vector<int>>& groups,
                        double tolerance, int maxRounds, std::vector<TextureSurface>& textures) {
    const SeamGraph& g = ac.in.g;
    const ChartOptions& opt = ac.in.opt;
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
        parallelFor(static_cast<int>(which.size()), ac.in.threads, ac.in.context, [&](int i) {
            const int k = which[i];
            groupGap[k] = sewnGap(g, *ac.rows, textures, sewn[k], groupSize[k]);
        });
    };
    std::vector<int> all(ng);
    for (int k = 0; k < ng; ++k) all[k] = k;
    measureGaps(all);
    out.gapBefore = ng ? *std::max_element(groupGap.begin(), groupGap.end()) : 0.0;
    // Per patch: rows at its sewn points only (docs/method.md, §5.8); the rest of the net follows
    // through the smoothness rows. Pinning the free boundary instead makes the displacement
    // jump at the corners where a sewn edge meets a free one, and the control net overshoots
    // into fold-overs.
    std::vector<std::vector<int>> incident(n);
    for (int p : members)
        for (int s : (*ac.incidentOf)[p])
            if (active[s]) incident[p].push_back(s);
    const std::vector<std::vector<int>>& selfSprings = *ac.selfOf;
    std::vector<AdjustRows>& rows = *ac.cache;
    parallelFor(static_cast<int>(members.size()), ac.in.threads, ac.in.context, [&](int i) {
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
        auto addRow = [&](int r) {
            for (const auto& [col, v] : row) trip.emplace_back(r, col, v);
            row.clear();
        };
        for (int r = 0; r < ms; ++r) {
            ac.rows->appendRow(R.sewn[r].first, R.sewn[r].second, 0, 1.0, row);
            addRow(r);
        }
        // Rows Δ(uvA) − Δ(uvB) = 0 across a self seam.
        for (int r = ms; r < m; ++r) {
            ac.rows->appendRow(R.self[r - ms], true, 0, 1.0, row);
            ac.rows->appendRow(R.self[r - ms], false, 0, -1.0, row);
            addRow(r);
        }
        R.B.resize(m, nc);
        R.B.setFromTriplets(trip.begin(), trip.end());
        Eigen::SparseMatrix<double> A = (R.B.transpose() * R.B).pruned();
        double meanDiag = 0.0;
        for (int k = 0; k < nc; ++k) meanDiag += A.coeff(k, k);
        meanDiag = std::max(meanDiag / nc, 1e-300);
        const Eigen::SparseMatrix<double> D = differenceMatrix(T);
        A += (opt.adjustSmoothness * opt.adjustSmoothness * meanDiag) * Eigen::SparseMatrix<double>(D.transpose() * D);
        // A pole must move as one point, or the map tears open there.
        const Eigen::SparseMatrix<double> Tie =
            tieMatrix(T.countU, T.countV, collapsedEdges(ac.in.model.patches[p].surface));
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
        parallelFor(static_cast<int>(moving.size()), ac.in.threads, ac.in.context, [&](int i) {
            const int p = moving[i];
            AdjustRows& R = rows[p];
            change[p].resize(0, 0);
            if (!R.ok) return;
            const int m = static_cast<int>(R.B.rows());
            Eigen::MatrixXd delta = Eigen::MatrixXd::Zero(m, 2);
            for (int r = 0; r < static_cast<int>(R.sewn.size()); ++r) {
                const Spring& sp = g.springs[R.sewn[r].first];
                const Eigen::Vector2d a = ac.rows->at(textures[sp.a], R.sewn[r].first, true);
                const Eigen::Vector2d b = ac.rows->at(textures[sp.b], R.sewn[r].first, false);
                // To the spring's centre, or to its other end where that patch holds still.
                const bool mine = R.sewn[r].second;
                const Eigen::Vector2d target = moves[mine ? sp.b : sp.a] ? Eigen::Vector2d(0.5 * (a + b)) : (mine ? b : a);
                delta.row(r) = (target - (mine ? a : b)).transpose();
            }
            change[p] = R.ldlt->solve(Eigen::MatrixXd(R.B.transpose() * delta));
        });
        if (ac.in.context) ac.in.context->throwIfCancelled();
        for (int p : moving)
            for (int k = 0; k < static_cast<int>(change[p].rows()); ++k) textures[p].points[k] += change[p].row(k).transpose();
        ++out.rounds;
        measureGaps(open);
    }
    out.gapAfter = ng ? *std::max_element(groupGap.begin(), groupGap.end()) : 0.0;
    return out;
}

void adjustCharts(const ChartInputs& in, const AdjustContext& actx, const std::vector<TextureSurface>& grown,
                  const std::vector<std::vector<int>>& patchSeams, RigidPlacement& S, ChartChecks& checks,
                  ChartResult& out) {
    const Model& model = in.model;
    const SeamGraph& g = in.g;
    const ChartOptions& opt = in.opt;
    const int n = static_cast<int>(model.patches.size());
    const int ns = static_cast<int>(g.seams.size());
    const int nsp = static_cast<int>(g.springs.size());
    auto seamActive = [&](int s) { return out.seamStates[s] == SeamState::Sewn; };
    // Beyond the paper: where closing the last gaps folds a patch or overlaps two, the
    // chart keeps growing's textures, and where that fails too a seam is cut (the widest
    // rigid gap first) and the charts are adjusted again, so the adjustment never trades a
    // gap for a fold.
    std::vector<double> rigidGap(ns, 0.0);  // largest spring gap of each seam in the rigid placement
    for (int k = 0; k < nsp; ++k) {
        const Spring& sp = g.springs[k];
        if (sp.a == sp.b) continue;
        const double d = (S.end(g, k, true) - S.end(g, k, false)).norm();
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
        const std::vector<char> broken = checks.broken(out.textures, todo);
        overlapping = opt.removeOverlaps ? checks.overlapsWithin(out.textures, todo) : std::vector<std::pair<int, int>>{};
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
        // elsewhere in the same chart is cut now, so that a large chart with many problems
        // does not take one pass, each adjusting the whole chart again, per cut.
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
        assignCharts(g, out);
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
            worst = std::max(worst, sewnGap(g, *actx.rows, out.textures, springs, groupSizeOf(grown, ch)));
        }
        fin.gapAfter = worst;
    }
    out.stats.adjustRounds = fin.rounds;
    out.stats.maxGapBefore = fin.gapBefore;
    out.stats.maxGapAfter = fin.gapAfter;
    // Passes after the first checked only the charts they split; the figure is every chart's.
    if (passes > 1 && opt.removeOverlaps) overlapping = checks.overlapsWithin(out.textures, out.charts);
    out.stats.overlapsWithinCharts = static_cast<int>(overlapping.size());
}

}  // namespace nurbs_atlas::detail
