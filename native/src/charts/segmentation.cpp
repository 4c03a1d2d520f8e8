// Stage 5 of buildCharts: charts grown from single patches, seam by seam (stages.h).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>
#include <tuple>

#include "charts/stages.h"

namespace nurbs_atlas::detail {
namespace {

/// A trial adjustment (to see whether a chart can be closed without folds or overlaps)
/// needs the shape of the deformation, not its last digits.
constexpr double kTrialTolerance = 1e-6;
constexpr int kTrialRounds = 10;
/// Relative difference of two seam ranks below which they count as equal (see the growing order).
constexpr double kRankTie = 1e-5;
/// How many sewn seams around the seams a growing trial sews its relaxation reaches.
constexpr std::size_t kWindow = 2;
/// A join whose rigid move lays a patch of its window over another of the two charts by more
/// than this share of the smaller one's area fails before its relaxation: relaxing moves the
/// window's patches by about the seam's gaps and keeps them near their flattened shapes, so it
/// does not clear an overlap of that size (the overlap test after it allows 1e-5).
constexpr double kGrossOverlap = 0.3;
/// The tolerances growing passes through below the threshold, a 1-2-5 series: charts grow
/// at each in turn, then at the threshold itself.
constexpr double kLadder[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};

/// The order in which charts grow: a seam's largest spring length ratio in the rigid
/// relaxation of the whole model (§5.5), times the feature term 10^(1 − n·n) (×1 smooth, ×10
/// a right angle, ×100 a fold-back), smallest first, so that the seams that deform least are
/// sewn first and sharp features last. The order does not depend on the threshold. Cuts every
/// sewn seam (growing starts from single patches) and returns the seams to grow along, in order.
std::vector<int> growingOrder(const SeamGraph& g, RigidPlacement& S, ChartResult& out) {
    const int ns = static_cast<int>(g.seams.size());
    std::vector<double> rank(ns, 0.0);
    for (int k = 0; k < ns; ++k)
        if (out.seamStates[k] == SeamState::Sewn) {
            for (int id : g.seams[k].springs)
                if (S.active[id])
                    rank[k] = std::max(rank[k], S.ratio(g, id) * std::pow(10.0, 1.0 - g.springs[id].normalDot));
            out.seamStates[k] = SeamState::CutSegmentation;
            for (int id : g.seams[k].springs) S.active[id] = 0;
        }
    std::vector<int> order;
    for (int k = 0; k < ns; ++k)
        if (out.seamStates[k] == SeamState::CutSegmentation) order.push_back(k);
    // Ranks in units of kRankTie of the largest: symmetric seams (a mirrored part) differ only
    // by rounding and by the relaxation's tolerance, and must be tried in the same order at any
    // scale or position of the model.
    const double top = ns ? std::max(*std::max_element(rank.begin(), rank.end()), 1e-300) : 1.0;
    std::vector<long long> key(ns);
    for (int k = 0; k < ns; ++k) key[k] = std::llround(rank[k] / top / kRankTie);
    std::sort(order.begin(), order.end(), [&](int x, int y) { return key[x] != key[y] ? key[x] < key[y] : x < y; });
    for (std::size_t i = 0; i < order.size(); ++i) out.sewOrder[order[i]] = static_cast<int>(i);
    return order;
}

/// A trial sews seam k between charts X and Y (X = Y: a slit). It relaxes only the patches
/// within kWindow sewn seams of the seam (the rest of both charts holds still), after moving
/// chart Y rigidly onto chart X along it; what it changes is checked: the window's patches for
/// the tolerance, and their outlines (and Y's) against the whole chart for overlaps. It reads
/// and writes nothing outside charts X and Y (the window follows sewn springs, which stay
/// inside a chart), so trials on disjoint charts run side by side; each is then kept or undone
/// in the growing order (Grower::commit).
struct Trial {
    int k = -1, X = -1, Y = -1;
    std::vector<int> grp;                                ///< the patches of X and Y, sorted
    std::vector<std::pair<int, TextureSurface>> saved;  ///< what the trial moved, as it was
    bool ok = false;
    double least = 0.0;  ///< the least tolerance at which it could have passed
    /// The patches whose textures and sewn springs decide the trial's relaxation, adjustment,
    /// tolerance and fold tests (its window and the fixed ends of the window's springs), with
    /// their versions when it ran.
    std::vector<std::pair<int, long>> deps;
    /// Where it failed on an overlap: a pair of patches that overlapped.
    std::vector<std::pair<int, int>> overlaps;
    std::vector<std::pair<int, TextureSurface>> result;  ///< where it passed: what it moved, as moved
};

/// A worker's own copy of the charts as the batch found them (the textures and the sewn
/// springs), which its trials change and put back: trials of one batch that meet the same
/// charts run side by side, each on the state before the batch.
struct Slot {
    std::vector<TextureSurface> grown;
    std::vector<char> active;
    std::size_t changedAt = 0, sewnAt = 0;  ///< how far it has followed Grower's changed_ and sewn_
    std::vector<char> inWindow;
    std::vector<double> need;
    std::vector<AdjustRows> adjustRows;  ///< the adjustment's cache, of this worker's trials
};

/// Growing: every patch starts as a chart of its own, and the seams are sewn in the growing
/// order where the two charts they join, relaxed as one (charts/relax.h), keep the tolerance
/// without fold-over or overlap. A seam whose charts are one already stays a slit.
class Grower {
public:
    Grower(const ChartInputs& in, const AdjustContext& actx, RigidPlacement& S, ChartChecks& checks, ChartResult& out)
        : in_(in), g_(in.g), actx_(actx), S_(S), checks_(checks), out_(out), n_(static_cast<int>(in.model.patches.size())),
          bound_{S.theta0, S.alpha}, terms_(in.g, S.rows) {
        grown.resize(n_);
        energy_.resize(n_);
        orientation_.resize(n_);
        parallelFor(n_, in.threads, in.context, [&](int p) {
            energy_[p] = rigidEnergy(in.model.patches[p], S.local[p], out.placements[p].orientation);
            orientation_[p] = out.placements[p].orientation;
            grown[p] = S.local[p];
            for (auto& x : grown[p].points) x = S.R[p] * x + S.c[p];
            out.placements[p].rotation = S.theta[p];
            out.placements[p].translation = S.c[p];
        });
        compOf_.resize(n_);
        memberOf_.resize(n_);
        for (int p = 0; p < n_; ++p) {
            compOf_[p] = p;
            memberOf_[p] = {p};
        }
        version_.assign(n_, 0);
        patchVersion_.assign(n_, 0);
        failed_.resize(g_.seams.size());
        const int workers = in.threads > 0 ? in.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
        batchSize_ = static_cast<std::size_t>(4 * workers);
        slots_.resize(workers);
        tainted_.assign(n_, 0);
        claimed_.assign(n_, 0);
    }

    /// Charts join along one seam at a time, so that a chart is never closed around a hole
    /// before it has taken in what it can (a chart may keep slits for a while); every seam
    /// between two charts is tried in turn. The tolerance rises through kLadder to the
    /// threshold, each pass starting from the charts the last one left: the charts at a
    /// threshold are those at every smaller tolerance of the ladder, grown further, so that a
    /// larger threshold never gives more (an early join that a larger tolerance lets through
    /// cannot keep later joins of the smaller one from passing). A seam whose last trial joined
    /// the same charts as they are still is tried again only where the tolerance has risen to
    /// what that trial needed. Then the slits are sewn where their chart keeps the tolerance
    /// closed. Progress: one unit per seam, as the first pass reaches it.
    void grow(const std::vector<int>& order) {
        RunContext* context = in_.context;
        if (context) context->advance(static_cast<long>(g_.seams.size() - order.size()));
        std::vector<double> ladder;
        for (double r : kLadder)
            if (r < in_.opt.threshold * (1.0 - 1e-9)) ladder.push_back(r);
        ladder.push_back(in_.opt.threshold);
        auto betweenCharts = [&](int k) {
            const int a = compOf_[g_.seams[k].a], b = compOf_[g_.seams[k].b];
            return std::pair<int, int>(std::min(a, b), std::max(a, b));
        };
        for (std::size_t i = 0; i < ladder.size(); ++i) {
            const double r = ladder[i];
            checks_.setTolerance(r, std::vector<double>(ladder.begin() + static_cast<long>(i) + 1, ladder.end()));
            pass(order, betweenCharts,
                 [&](int k, int X, int Y) { return X != Y && (failed_[k].need <= r || !repeats(failed_[k], X, Y)); },
                 [&](int) {
                     if (i == 0 && context) context->advance();
                 });
        }
        pass(order, betweenCharts,
             [&](int k, int X, int Y) { return out_.seamStates[k] == SeamState::CutSegmentation && X == Y; },
             [](int) {});
    }

    std::vector<TextureSurface> grown;  ///< the charts as texture NURBS in chart space

private:
    /// Per seam its last failed trial: the charts and their versions (per chart label, how many
    /// joins and slits it has taken: a trial of the same seam between the same two charts at
    /// the same versions repeats one exactly), and the least tolerance at which that trial
    /// could have passed (infinite: a fold or an overlap, which no tolerance mends).
    struct Failed {
        int x = -1, y = -1;
        long vx = -1, vy = -1;
        double need = 0.0;
        std::vector<std::pair<int, long>> deps;
        std::vector<std::array<long, 4>> overlaps;  ///< (p, q, version of p, version of q)
    };

    /// Whether seam k's trial between charts X and Y now would repeat its last failed one (at
    /// a tolerance it needs no more than). The trial moves chart Y rigidly and relaxes its
    /// window; what it tests depends only on its patches (Trial::deps), and where it found an
    /// overlap, on the overlapping pair: while none of them has changed since it repeats,
    /// however the two charts have grown elsewhere. It needs the same chart labels too (a chart
    /// that takes a new label has moved).
    bool repeats(const Failed& f, int X, int Y) const {
        if (f.x != X || f.y != Y) return false;
        if (f.vx == version_[X] && f.vy == version_[Y]) return true;
        const bool same = std::all_of(f.deps.begin(), f.deps.end(),
                                      [&](const auto& d) { return patchVersion_[d.first] == d.second; });
        if (!same || f.overlaps.empty()) return same;
        return std::any_of(f.overlaps.begin(), f.overlaps.end(), [&](const auto& o) {
            return patchVersion_[o[0]] == o[2] && patchVersion_[o[1]] == o[3];
        });
    }

    /// One pass over `order`. Trials run in batches of the seams that come next in the order,
    /// side by side, each on the charts as the batch found them (Slot): first those whose charts
    /// no earlier seam of the batch may change, then, in the room left, those whose charts one
    /// may join. Their verdicts are then taken in order, and a seam whose charts a seam before
    /// it in the batch has joined (or may have: one waiting itself) waits for the next batch. So
    /// every seam meets its charts as it would one trial at a time, in order, and the charts do
    /// not depend on the thread count. Most trials fail and change nothing, so most of the room
    /// filled is kept. `decide(k, X, Y)`:
    /// whether to try seam k between charts X and Y now; `first(k)`: once per seam, in order,
    /// as the pass reaches it.
    template <class Charts, class Decide, class First>
    void pass(const std::vector<int>& order, const Charts& chartsOf, const Decide& decide, const First& first) {
        const std::size_t lookahead = 16 * batchSize_;
        std::vector<char> done(order.size(), 0), reached(order.size(), 0);
        constexpr int kWaits = -2;
        struct Considered {
            std::size_t at;
            int X, Y;
            int trial;  ///< in the batch, -1: not tried now, kWaits: left for the next batch
        };
        std::vector<Considered> considered;
        std::vector<Trial> batch;
        std::vector<int> tainted, claims;
        for (std::size_t pos = 0;;) {
            while (pos < order.size() && done[pos]) ++pos;
            if (pos == order.size()) break;
            // First the seams whose charts no seam before them in the batch may change (as
            // waiting for them would); then, while the batch has room, those that wait, in order,
            // tried on the charts as they are now.
            auto tryNow = [&](Considered& c) {
                const int k = order[c.at];
                if (!decide(k, c.X, c.Y)) {
                    c.trial = -1;
                    return;
                }
                c.trial = static_cast<int>(batch.size());
                Trial& t = batch.emplace_back();
                t.k = k;
                t.X = c.X;
                t.Y = c.Y;
            };
            for (std::size_t j = pos; j < order.size() && j < pos + lookahead && batch.size() < batchSize_; ++j) {
                if (done[j]) continue;
                const int k = order[j];
                const auto [X, Y] = chartsOf(k);
                if (!reached[j]) {
                    reached[j] = 1;
                    first(k);
                }
                const bool waits = claimed_[X] || claimed_[Y];
                for (int x : {X, Y})
                    if (!claimed_[x]) {
                        claimed_[x] = 1;
                        claims.push_back(x);
                    }
                considered.push_back({j, X, Y, kWaits});
                if (!waits) tryNow(considered.back());
            }
            for (Considered& c : considered)
                if (c.trial == kWaits && batch.size() < batchSize_) tryNow(c);
            for (int x : claims) claimed_[x] = 0;
            claims.clear();
            std::atomic<std::size_t> next{0};
            const int workers = static_cast<int>(std::min(slots_.size(), batch.size()));
            parallelFor(workers, in_.threads, in_.context, [&](int w) {
                for (std::size_t i; (i = next.fetch_add(1)) < batch.size();) {
                    if (in_.context && in_.context->cancelled()) return;
                    run(batch[i], slots_[w]);
                }
            });
            if (in_.context) in_.context->throwIfCancelled();
            for (const Considered& c : considered) {
                const bool wait = c.trial == kWaits || tainted_[c.X] || tainted_[c.Y];
                if (!wait) {
                    done[c.at] = 1;
                    if (c.trial >= 0) commit(batch[c.trial]);
                }
                if (wait || (c.trial >= 0 && batch[c.trial].ok))
                    for (int x : {c.X, c.Y})
                        if (!tainted_[x]) {
                            tainted_[x] = 1;
                            tainted.push_back(x);
                        }
            }
            for (int x : tainted) tainted_[x] = 0;
            tainted.clear();
            considered.clear();
            batch.clear();
        }
    }

    /// Brings a worker's copy up to the charts as they are (Slot), the first time a whole copy.
    void sync(Slot& s) const {
        if (s.grown.empty()) {
            s.grown = grown;
            s.active = S_.active;
            s.changedAt = changed_.size();
            s.sewnAt = sewn_.size();
            s.inWindow.assign(n_, 0);
            s.adjustRows.resize(n_);
        }
        for (; s.changedAt < changed_.size(); ++s.changedAt) s.grown[changed_[s.changedAt]] = grown[changed_[s.changedAt]];
        for (; s.sewnAt < sewn_.size(); ++s.sewnAt) s.active[sewn_[s.sewnAt]] = 1;
    }

    /// The trial (see Trial) on worker copy `s`, leaving its verdict in `t` (and, where it
    /// passed, what it moved in t.result) and `s` as it found it.
    void run(Trial& t, Slot& s) {
        sync(s);
        const Seam& sm = g_.seams[t.k];
        for (int id : sm.springs) s.active[id] = 1;
        tryJoin(t, s);
        if (t.ok) {
            t.result.reserve(t.saved.size());
            for (const auto& [p, tex] : t.saved) t.result.emplace_back(p, s.grown[p]);
        }
        for (auto& [p, tex] : t.saved) s.grown[p] = std::move(tex);  // commit reads only which patches
        for (int id : sm.springs) s.active[id] = 0;
    }

    /// The trial's body: join (or close) and test, on `s`, which run puts back.
    void tryJoin(Trial& t, Slot& s) {
        const int X = t.X, Y = t.Y;
        const Seam& sm = g_.seams[t.k];
        std::vector<TextureSurface>& grown = s.grown;
        std::vector<char>& inWindow = s.inWindow;
        t.grp = memberOf_[X];
        if (X != Y) {
            t.grp.insert(t.grp.end(), memberOf_[Y].begin(), memberOf_[Y].end());
            std::inplace_merge(t.grp.begin(), t.grp.begin() + static_cast<long>(memberOf_[X].size()), t.grp.end());
            for (int p : memberOf_[Y]) t.saved.emplace_back(p, grown[p]);
        }
        if (X != Y) moveOnto(sm, Y, grown);
        const std::vector<int> window = windowOf(sm, inWindow, s.active);
        for (int p : window)
            if (X == Y || compOf_[p] != Y) t.saved.emplace_back(p, grown[p]);
        const std::vector<int> springs = springsOf(window, inWindow, s.active);
        for (int p : window) t.deps.emplace_back(p, patchVersion_[p]);
        for (int sp : springs)
            for (int p : {g_.springs[sp].a, g_.springs[sp].b})
                if (!inWindow[p]) t.deps.emplace_back(p, patchVersion_[p]);
        std::sort(t.deps.begin(), t.deps.end());
        t.deps.erase(std::unique(t.deps.begin(), t.deps.end()), t.deps.end());
        // What lies outside the window only moves rigidly with chart Y: where such a patch of
        // Y overlaps one of X outside the window, nothing the trial does mends it, and it
        // fails now (the same verdict as after its relaxation, without it). So does a join
        // whose move lays a window patch far over another (kGrossOverlap).
        if (X != Y && in_.opt.removeOverlaps) {
            t.overlaps = overlapsNear(t.grp, inWindow, Y, Pairs::Fixed, failed_[t.k], s);
            if (t.overlaps.empty())
                t.overlaps = overlapsNear(t.grp, inWindow, Y, Pairs::Window, failed_[t.k], s, kGrossOverlap);
            if (!t.overlaps.empty()) {
                t.ok = false;
                t.least = std::numeric_limits<double>::infinity();
                for (int p : window) inWindow[p] = 0;
                return;
            }
        }
        relaxChart(g_, S_.rows, terms_, window, springs, energy_, orientation_, bound_, RelaxOptions{}, grown);
        // The tolerance is tested first on the relaxed window: closing its last gaps moves the
        // control points by about those gaps and does not bring back a window that missed it,
        // so a trial that fails here costs no adjustment. What passes is closed, tested for
        // overlaps (where most trials that get this far fail) and then again for the
        // tolerance, fold-overs at the quadrature's nodes too (the costlier test).
        auto test = [&](bool exact) {
            const std::vector<char> bad = checks_.broken(grown, {window}, &s.need, exact);
            t.ok = std::none_of(window.begin(), window.end(), [&](int p) { return bad[p] != 0; });
            t.least = 0.0;
            for (int p : window) t.least = std::max(t.least, s.need[p]);
        };
        test(false);
        if (t.ok) {
            const AdjustContext own{actx_.in, &s.adjustRows, actx_.incidentOf, actx_.selfOf, actx_.rows};
            adjustTextures(own, s.active, grown, {window}, kTrialTolerance, kTrialRounds, grown);
        }
        if (t.ok && in_.opt.removeOverlaps) {
            t.overlaps = overlapsNear(t.grp, inWindow, Y, Pairs::Window, failed_[t.k], s);
            t.ok = t.overlaps.empty();
            if (!t.ok) t.least = std::numeric_limits<double>::infinity();
        }
        if (t.ok) test(true);
        for (int p : window) inWindow[p] = 0;
    }

    /// Keeps the trial (the charts join) or undoes everything it did.
    void commit(Trial& t) {
        ++out_.stats.trials;
        if (t.ok) {
            out_.seamStates[t.k] = SeamState::Sewn;
            for (int id : g_.seams[t.k].springs) {
                S_.active[id] = 1;
                sewn_.push_back(id);
            }
            for (auto& [p, tex] : t.result) {
                grown[p] = std::move(tex);
                changed_.push_back(p);
            }
            // What the join changed: the patches it moved or relaxed, and the two the seam's
            // springs now join.
            for (const auto& [p, tex] : t.saved) ++patchVersion_[p];
            ++patchVersion_[g_.seams[t.k].a];
            ++patchVersion_[g_.seams[t.k].b];
            for (int p : memberOf_[t.Y]) compOf_[p] = t.X;
            if (t.X != t.Y) memberOf_[t.Y].clear();
            memberOf_[t.X] = std::move(t.grp);
            ++version_[t.X];
            return;
        }
        Failed& f = failed_[t.k];
        f = {t.X, t.Y, version_[t.X], version_[t.Y], t.least, std::move(t.deps), {}};
        for (const auto& [p, q] : t.overlaps) f.overlaps.push_back({p, q, patchVersion_[p], patchVersion_[q]});
    }

    /// Moves chart Y by the rigid motion that best meets the other chart at seam `sm`'s
    /// springs (a translation only where the alignment bounds the patches' rotations).
    void moveOnto(const Seam& sm, int Y, std::vector<TextureSurface>& grown) const {
        double W = 0.0;
        Eigen::Vector2d xs = Eigen::Vector2d::Zero(), ys = Eigen::Vector2d::Zero();
        std::vector<std::tuple<double, Eigen::Vector2d, Eigen::Vector2d>> pairs;
        for (int id : sm.springs) {
            const Spring& sp = g_.springs[id];
            Eigen::Vector2d a = S_.rows.at(grown[sp.a], id, true);
            Eigen::Vector2d b = S_.rows.at(grown[sp.b], id, false);
            if (compOf_[sp.a] == Y) std::swap(a, b);
            pairs.emplace_back(sp.weight, a, b);
            W += sp.weight;
            xs += sp.weight * a;
            ys += sp.weight * b;
        }
        if (!(W > 0.0)) return;
        xs /= W;
        ys /= W;
        Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
        for (const auto& [w, a, b] : pairs) H += w * (b - ys) * (a - xs).transpose();
        const bool free = in_.opt.strictness == Strictness::None;
        const Eigen::Matrix2d R = rot(free ? std::atan2(H(0, 1) - H(1, 0), H(0, 0) + H(1, 1)) : 0.0);
        for (int p : memberOf_[Y])
            for (auto& x : grown[p].points) x = R * (x - ys) + xs;
    }

    /// The patches within kWindow sewn seams of seam `sm`'s two, sorted, marked in `inWindow`.
    std::vector<int> windowOf(const Seam& sm, std::vector<char>& inWindow, const std::vector<char>& active) const {
        std::vector<int> window = {sm.a, sm.b};
        inWindow[sm.a] = inWindow[sm.b] = 1;
        for (std::size_t at = 0, ring = 0; ring < kWindow; ++ring) {
            const std::size_t end = window.size();
            for (; at < end; ++at)
                for (int s : S_.incident[window[at]]) {
                    if (!active[s]) continue;
                    const int q = g_.springs[s].a == window[at] ? g_.springs[s].b : g_.springs[s].a;
                    if (!inWindow[q]) {
                        inWindow[q] = 1;
                        window.push_back(q);
                    }
                }
        }
        std::sort(window.begin(), window.end());
        return window;
    }

    /// The active springs of `patches`, each once; an end outside them is held fixed.
    std::vector<int> springsOf(const std::vector<int>& patches, const std::vector<char>& inside,
                               const std::vector<char>& active) const {
        std::vector<int> springs;
        for (int p : patches)
            for (int s : S_.incident[p])
                if (active[s] && (g_.springs[s].a == p || !inside[g_.springs[s].a])) springs.push_back(s);
        return springs;
    }

    /// The first pair found where a patch of the window, or of chart Y, overlaps another patch
    /// of `grp` (the charts X and Y) that the trial may have moved against it, or none (the
    /// control points' box of a texture holds it, so only pairs whose boxes meet are
    /// outlined). The pairs that overlapped in the seam's last failed trial are tested first.
    /// `which`: the pairs with a window patch, or those of Y outside the window with X outside
    /// it, which only Y's rigid move changes (a join, X ≠ Y). `share`: the overlap allowed (as
    /// ChartChecks::overlapping).
    enum class Pairs { Window, Fixed };
    std::vector<std::pair<int, int>> overlapsNear(const std::vector<int>& grp, const std::vector<char>& window, int Y,
                                                  Pairs which, const Failed& last, const Slot& s,
                                                  double share = -1.0) const {
        const std::vector<TextureSurface>& grown = s.grown;
        const int m = static_cast<int>(grp.size());
        std::vector<Box2> hull(m);
        for (int i = 0; i < m; ++i) hull[i] = hullOf(grown[grp[i]]);
        // The pairs the trial may have changed, each once: O(moved × chart), not O(chart²).
        std::vector<std::pair<int, int>> pairs;
        auto add = [&](int i, int j) {
            if (hull[i].overlaps(hull[j])) pairs.emplace_back(grp[i], grp[j]);
        };
        for (int i = 0; i < m; ++i) {
            const bool yi = compOf_[grp[i]] == Y;
            if (which == Pairs::Window ? !window[grp[i]] : window[grp[i]] || !yi) continue;
            for (int j = 0; j < m; ++j) {
                if (j == i) continue;
                if (which == Pairs::Window) {
                    if (!window[grp[j]] || j > i) add(i, j);
                } else if (compOf_[grp[j]] != Y && !window[grp[j]]) {
                    add(i, j);
                }
            }
        }
        std::stable_partition(pairs.begin(), pairs.end(), [&](const std::pair<int, int>& pq) {
            return std::any_of(last.overlaps.begin(), last.overlaps.end(), [&](const auto& o) {
                return (o[0] == pq.first && o[1] == pq.second) || (o[0] == pq.second && o[1] == pq.first);
            });
        });
        return checks_.overlapping(grown, pairs, 1, &s.active, share);
    }

    const ChartInputs& in_;
    const SeamGraph& g_;
    const AdjustContext& actx_;
    RigidPlacement& S_;
    ChartChecks& checks_;
    ChartResult& out_;
    const int n_;
    const RotationBound bound_;
    const SeamTerms terms_;  ///< per seam, its springs' part of a relaxation
    std::vector<RigidEnergy> energy_;  ///< per patch, independent of where it lies
    std::vector<int> orientation_;     ///< per patch, as placed
    std::vector<int> compOf_;          ///< per patch: its chart, labelled by its lowest patch
    std::vector<std::vector<int>> memberOf_;  ///< per chart label: its patches, sorted
    std::vector<long> version_;
    std::vector<long> patchVersion_;  ///< per patch: how many joins have changed its texture or its sewn springs
    std::vector<Failed> failed_;
    std::size_t batchSize_ = 1;
    std::vector<Slot> slots_;     ///< per worker
    std::vector<char> tainted_;   ///< per chart label: a seam of the batch being kept joined it, or waits
    std::vector<char> claimed_;   ///< per chart label: a seam of the batch forming may change it
    std::vector<int> changed_;    ///< the patches whose texture each kept join changed, in turn (for Slot)
    std::vector<int> sewn_;       ///< the springs each kept join sewed, in turn
};

}  // namespace

std::vector<TextureSurface> growCharts(const ChartInputs& in, const AdjustContext& actx, RigidPlacement& S,
                                       ChartChecks& checks, ChartResult& out) {
    const SeamGraph& g = in.g;
    const std::vector<int> order = growingOrder(g, S, out);
    Grower grower(in, actx, S, checks, out);
    grower.grow(order);
    for (int k = 0; k < static_cast<int>(g.springs.size()); ++k)
        if (S.active[k]) {
            out.stats.longestRemainingRatio = std::max(out.stats.longestRemainingRatio, S.ratio(g, k));
            out.stats.longestRemaining = std::max(out.stats.longestRemaining, (S.end(g, k, true) - S.end(g, k, false)).norm());
        }
    for (int k = 0; k < static_cast<int>(g.seams.size()); ++k)
        out.stats.cuts += out.seamStates[k] == SeamState::CutSegmentation;
    out.stats.relaxations = S.relaxations;
    return std::move(grower.grown);
}

}  // namespace nurbs_atlas::detail
