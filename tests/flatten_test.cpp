#include <catch2/catch.hpp>

#include <cmath>

#include "fixtures.h"
#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/texture_fit.h"

using namespace nurbs_atlas;
using namespace fixtures;

namespace {

struct Flattened {
    FlattenResult flat;
    FitResult fit;
    DistortionMetrics metrics;
};

Flattened run(const Patch& p, FlattenOptions opt = {}) {
    Flattened f;
    f.flat = flattenPatch(p, opt);
    f.fit = fitTextureSurface(p, f.flat);
    f.metrics = continuousDistortion(p, f.fit.texture, 4, f.flat.orientation);
    return f;
}

bool finite(const FlattenResult& r) {
    for (const auto& t : r.flat)
        if (!std::isfinite(t.x()) || !std::isfinite(t.y())) return false;
    return std::isfinite(r.energy);
}

/// The non-developable fixtures of the paper's diagonal comparison.
std::vector<Patch> curvedPatches() {
    return {patchOf(sphereOctant(), "sphere octant"), patchOf(torusPatch(), "torus patch"),
            patchOf(hyperbolicParaboloid(), "saddle z = xy"), patchOf(monkeySaddle(), "monkey saddle"),
            patchOf(blenderStyleSphere(), "Blender-style sphere with poles")};
}

/// Whether every cell of the flattening is convex and keeps its orientation: each
/// of its four corner triangles (a corner and its two neighbours) has positive
/// area where its 3D triangle has any. A stronger test than FlattenResult::foldovers,
/// which looks at the quad's area alone.
int flippedCornerTriangles(const FlattenResult& r) {
    Eigen::Vector3d lo = r.points[0], hi = r.points[0];
    for (const auto& p : r.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double minArea = 1e-12 * (hi - lo).squaredNorm();  // below: a pole corner (rounding), as in flatten.cpp
    int flipped = 0;
    for (int j = 0; j < r.cellsV; ++j)
        for (int i = 0; i < r.cellsU; ++i) {
            if (!r.activeCell[j * r.cellsU + i]) continue;
            const int v[4] = {j * (r.cellsU + 1) + i, j * (r.cellsU + 1) + i + 1, (j + 1) * (r.cellsU + 1) + i + 1,
                              (j + 1) * (r.cellsU + 1) + i};
            for (int k = 0; k < 4; ++k) {
                const int a = v[k], b = v[(k + 1) % 4], c = v[(k + 3) % 4];
                const double area3 = (r.points[b] - r.points[a]).cross(r.points[c] - r.points[a]).norm();
                if (!(area3 > minArea)) continue;
                const Eigen::Vector2d d1 = r.flat[b] - r.flat[a], d2 = r.flat[c] - r.flat[a];
                if (!(r.orientation * (d1.x() * d2.y() - d1.y() * d2.x()) > 0.0)) ++flipped;
            }
        }
    return flipped;
}

/// The patch flattened with two diagonals and with one (the paper's Table 1 comparison).
std::pair<Flattened, Flattened> twoAndOneDiagonals(const Patch& p) {
    FlattenOptions one;
    one.diagonals = Diagonals::One;
    return {run(p), run(p, one)};
}

}  // namespace

TEST_CASE("developable patches flatten with stretch 1", "[flatten]") {
    const std::vector<Patch> patches = {
        patchOf(warpedPlane(2.0, 1.0), "non-uniform plane"),
        patchOf(rationalPlane(), "rational non-uniform plane"),
        patchOf(polynomialCylinder(), "polynomial cylinder"),
        patchOf(cylinderPatch(), "rational cylinder"),
        patchOf(polynomialCone(), "polynomial cone"),
        patchOf(conePatch(), "rational cone"),
    };
    // Exact areas where they are known: planes 2 x 1, quarter cylinder r=1 h=2, cone frustum quarter.
    const double slant = std::hypot(1.0, 1.2);
    const double exact[6] = {2.0, 2.0, -1, M_PI, -1, M_PI / 2 * (1.5 + 0.5) * slant / 2 * 1.0};
    int k = 0;
    for (const Patch& p : patches) {
        const double want = exact[k] > 0 ? exact[k] : surfaceArea(p.surface, 16);
        ++k;
        const Flattened f = run(p);
        INFO(p.name << ": L2 " << f.metrics.l2Stretch << " Linf " << f.metrics.lInfStretch << " energy " << f.flat.energy
                    << " fit max " << f.fit.maxError << " iterations " << f.flat.iterations);
        CHECK(finite(f.flat));
        CHECK(f.flat.energy < 1e-16);
        CHECK(f.flat.foldovers == 0);
        CHECK(f.metrics.foldovers == 0);
        CHECK(f.metrics.l2Stretch <= 1.001);
        CHECK(f.metrics.lInfStretch <= 1.01);
        CHECK(f.metrics.area3D == Approx(want).epsilon(1e-5));
    }
}

TEST_CASE("curved patches: finite, fold-free flattening and texture, two diagonals beat one on L2 and Linf",
          "[flatten]") {
    for (const Patch& p : curvedPatches()) {
        const auto [two, single] = twoAndOneDiagonals(p);
        INFO(p.name << ": two L2 " << two.metrics.l2Stretch << " Linf " << two.metrics.lInfStretch << " | one L2 "
                    << single.metrics.l2Stretch << " Linf " << single.metrics.lInfStretch << " | dropped "
                    << two.flat.droppedSprings << " | texture fold-over samples " << two.metrics.foldovers);
        CHECK(finite(two.flat));
        CHECK(finite(single.flat));
        CHECK(std::isfinite(two.metrics.l2Stretch));
        CHECK(two.flat.foldovers == 0);
        CHECK(flippedCornerTriangles(two.flat) == 0);
        CHECK(two.metrics.foldovers == 0);  // the texture NURBS too, poles included
        CHECK(two.metrics.l2Stretch < single.metrics.l2Stretch);
        CHECK(two.metrics.lInfStretch < single.metrics.lInfStretch);
    }
}

TEST_CASE("the saddle z = x² − y²: two diagonals beat one on L2, and tie on Linf", "[flatten]") {
    // Its straight lines are the diagonals x = ±y of the grid, along which a single
    // diagonal spring is already exact: here the paper's Table 1 order holds on L2
    // but on L∞ one diagonal is ahead by 0.2 % (1.0449 against 1.0473, at a corner;
    // on the grid itself 1.0484 against 1.0488). On saddles whose straight lines
    // are not the diagonals (z = xy, the monkey saddle above) two win on both.
    const auto [two, single] = twoAndOneDiagonals(patchOf(saddle(), "saddle"));
    INFO("two L2 " << two.metrics.l2Stretch << " Linf " << two.metrics.lInfStretch << " | one L2 "
                   << single.metrics.l2Stretch << " Linf " << single.metrics.lInfStretch);
    CHECK(two.metrics.l2Stretch < single.metrics.l2Stretch);
    CHECK(std::abs(two.metrics.lInfStretch - single.metrics.lInfStretch) < 0.005 * single.metrics.lInfStretch);
    CHECK(two.metrics.foldovers == 0);
}

TEST_CASE("poles: zero-length springs are dropped, never NaN", "[flatten]") {
    const Patch sphere = patchOf(blenderStyleSphere(), "sphere");
    const FlattenResult r = flattenPatch(sphere);
    CHECK(r.droppedSprings >= 2 * 16);  // the two pole rows
    CHECK(finite(r));
    CHECK(r.foldovers == 0);
}

TEST_CASE("regression: a pole patch flattens the same at any coordinate offset", "[flatten]") {
    // A bicubic quarter disc whose first row collapses to the centre (as the
    // teapot's lid knob and bottom). At x offset 13.5758568 the pole row, evaluated, was 1e-15
    // long instead of 0 and entered the conformal start with weight 1e8: the
    // flattening stopped at energy 250 with a fold instead of 0.014.
    const NurbsSurface disc = bicubic([](double u, double v) {
        const double a = 0.5 * M_PI * u, r = 1.5 * v;
        return Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.15 * v * v);
    });
    const FlattenResult ref = flattenPatch(patchOf(disc, "disc"));
    for (double offset : {13.5758568, 13.575856799999999, 1e3 * M_PI, -7.25}) {
        NurbsSurface moved = disc;
        for (auto& p : moved.points) p.x() += offset;
        const FlattenResult r = flattenPatch(patchOf(moved, "disc"));
        INFO("offset " << offset << ": energy " << r.energy << " (at 0: " << ref.energy << ")");
        CHECK(r.energy == Approx(ref.energy).epsilon(1e-6).margin(1e-12));
        CHECK(r.foldovers == 0);
    }
}

TEST_CASE("regression: a pole of a quarter turn is one point of the flattening, a full turn's is left apart",
          "[flatten]") {
    // The teapot's lid knob (patches 20–23): a quarter disc whose first row is the centre. Its pole row
    // apart, fold-free Newton stopped at energy 14.4 (the paper solver: 2.9 with two
    // folds at the pole); welded, both reach 3.45 on the teapot without a fold.
    const NurbsSurface disc = bicubic([](double u, double v) {
        const double a = 0.5 * M_PI * u, r = 1.5 * v;
        return Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.4 * v * v);
    });
    FlattenOptions paper;
    paper.solver = FlattenSolver::Paper;
    const FlattenResult r = flattenPatch(patchOf(disc, "disc")), slow = flattenPatch(patchOf(disc, "disc"), paper);
    for (int i = 0; i <= r.cellsU; ++i) {
        CHECK(r.weld[i] == 0);  // row j = 0: the pole
        CHECK(r.flat[i] == r.flat[0]);
        CHECK(r.weld[(r.cellsU + 1) + i] == (r.cellsU + 1) + i);  // the next row is its own
    }
    CHECK(r.foldovers == 0);
    CHECK(slow.foldovers == 0);
    CHECK(r.energy <= slow.energy * (1 + 1e-9));
    const FitResult fit = fitTextureSurface(patchOf(disc, "disc"), r);
    CHECK(continuousDistortion(patchOf(disc, "disc"), fit.texture, 4, r.orientation).foldovers == 0);
    // Blender's sphere turns a full turn around each pole: its pole rows stay apart.
    const FlattenResult sphere = flattenPatch(patchOf(blenderStyleSphere(), "sphere"));
    for (std::size_t v = 0; v < sphere.weld.size(); ++v) CHECK(sphere.weld[v] == static_cast<int>(v));
}

/// The fixtures of the solver comparison, and the teapot's 32 patches where ../shared is present.
std::vector<Patch> solverComparisonPatches() {
    std::vector<Patch> patches = {patchOf(sphereOctant(), "octant"), patchOf(torusPatch(), "torus"),
                                  patchOf(saddle(), "saddle"), patchOf(blenderStyleSphere(), "sphere")};
    for (const Patch& p : readBpt(sharedModel("teapot.bpt")).patches) patches.push_back(p);
    return patches;
}

TEST_CASE("fold-free Newton reaches the fold-free paper solver's energy or lower on every teapot patch",
          "[flatten][shared]") {
    // Both solvers with fold prevention (the default): Newton under its barrier, the
    // paper solver halving any vertex move that would flip a corner triangle. The
    // texture of every patch is fold-free too (the spout patches 16–17 had 4 fold-over
    // samples each when Newton stopped at the first flip instead).
    FlattenOptions paper;
    paper.solver = FlattenSolver::Paper;
    for (const Patch& p : solverComparisonPatches()) {
        const FlattenResult fast = flattenPatch(p), slow = flattenPatch(p, paper);
        const FitResult fit = fitTextureSurface(p, fast);
        const DistortionMetrics m = continuousDistortion(p, fit.texture, 4, fast.orientation);
        INFO(p.name << ": Newton " << fast.energy << " (" << fast.iterations << " steps) paper " << slow.energy << " ("
                    << slow.iterations << " sweeps, " << slow.foldovers << " cells folded from its start); texture L2 "
                    << m.l2Stretch << " Linf " << m.lInfStretch);
        CHECK(fast.energy <= slow.energy * (1 + 1e-9) + 1e-300);
        CHECK(fast.foldovers == 0);
        CHECK(flippedCornerTriangles(fast) == 0);
        CHECK(m.foldovers == 0);
    }
}

TEST_CASE("the paper solver: fold prevention keeps it fold-free, and without it is the published solver", "[flatten]") {
    FlattenOptions guarded, published;
    guarded.solver = published.solver = FlattenSolver::Paper;
    published.preventFoldovers = false;
    // Blender's sphere: the published solver folds (57 cells); a move that would flip a
    // corner triangle is halved until it does not.
    const Patch sphere = patchOf(blenderStyleSphere(), "sphere");
    const FlattenResult a = flattenPatch(sphere, guarded), b = flattenPatch(sphere, published);
    INFO("guarded " << a.energy << " (" << a.foldovers << " folded), published " << b.energy << " (" << b.foldovers
                    << " folded)");
    CHECK(b.foldovers > 10);
    CHECK(a.foldovers == 0);
    CHECK(flippedCornerTriangles(a) == 0);
    CHECK(a.energy < a.startEnergy);  // still a descent
    // Where no move would flip anything, the guard never acts: the same result bit for bit.
    const Patch torus = patchOf(torusPatch(), "torus");
    const FlattenResult c = flattenPatch(torus, guarded), d = flattenPatch(torus, published);
    CHECK(c.energy == d.energy);
    CHECK(c.iterations == d.iterations);
    CHECK(c.flat == d.flat);
}

TEST_CASE("flattening is oriented: counter-clockwise from the kept side, mirrored for reversed patches", "[flatten]") {
    Patch p = patchOf(torusPatch(), "torus");
    const FlattenResult a = flattenPatch(p);
    p.reversed = true;
    const FlattenResult b = flattenPatch(p);
    CHECK(a.orientation == 1.0);
    CHECK(b.orientation == -1.0);
    CHECK(a.foldovers == 0);
    CHECK(b.foldovers == 0);
    CHECK(b.energy == Approx(a.energy).epsilon(1e-6));
    const FitResult fa = fitTextureSurface(p, a), fb = fitTextureSurface(p, b);
    CHECK(continuousDistortion(p, fa.texture, 4, 1.0).foldovers == 0);
    CHECK(continuousDistortion(p, fb.texture, 4, -1.0).foldovers == 0);
}

TEST_CASE("parallel flattening equals a one-thread run bit for bit", "[flatten]") {
    Model m = demoModel();
    for (auto s : {sphereOctant(), torusPatch(), saddle(), blenderStyleSphere()}) m.patches.push_back(patchOf(s, "x"));
    RunContext one(1), two(2);
    const auto a = flattenModel(m, {}, &one), b = flattenModel(m, {}, &two);
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        REQUIRE(a[i].flat.size() == b[i].flat.size());
        for (std::size_t k = 0; k < a[i].flat.size(); ++k) CHECK(a[i].flat[k] == b[i].flat[k]);
        CHECK(a[i].energy == b[i].energy);
    }
    CHECK(one.progress() == Approx(0.0));  // no total set: progress stays 0, advance counted
    // The whole flatten → fit → measure pipeline too.
    RunContext one2(1), two2(2);
    const ModelTexture ta = textureModel(m, {}, {}, &one2), tb = textureModel(m, {}, {}, &two2);
    CHECK(ta.overall.l2Stretch == tb.overall.l2Stretch);
    CHECK(ta.overall.lInfStretch == tb.overall.lInfStretch);
    for (std::size_t i = 0; i < ta.patches.size(); ++i) CHECK(ta.patches[i].fit.texture.points == tb.patches[i].fit.texture.points);
}

TEST_CASE("cancelling stops flattenModel with Cancelled", "[flatten]") {
    Model m = demoModel();
    RunContext ctx(1);
    ctx.cancel();
    CHECK_THROWS_AS(flattenModel(m, {}, &ctx), Cancelled);
}

TEST_CASE("trimmed patches: grid on the trim, holes carry no springs", "[flatten]") {
    const Model m = demoModel();
    const Patch& plate = m.patches[5];  // the plate with the hole
    REQUIRE(plate.isTrimmed());
    const Flattened f = run(plate);
    int inactive = 0;
    for (char c : f.flat.activeCell) inactive += !c;
    CHECK(inactive > 0);  // cells inside the hole
    CHECK(f.metrics.l2Stretch <= 1.001);
    CHECK(f.metrics.area3D == Approx(0.64 - M_PI * 0.25 * 0.25 * 0.64).epsilon(0.02));  // hole area in (u,v) scaled
    // A patch trimmed to its lower-left quarter: the grid spans only that quarter.
    Patch q = patchOf(saddle(), "quarter");
    TrimLoop loop;
    loop.curves.push_back(NurbsCurve2::polyline({{0, 0}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}, {0, 0}}));
    q.trims.push_back(loop);
    const FlattenResult r = flattenPatch(q);
    CHECK(r.params.back().x() == Approx(0.5));
    CHECK(r.params.back().y() == Approx(0.5));
}

TEST_CASE("fit is well posed with more control points than samples", "[fit]") {
    NurbsSurface s;
    s.orderU = s.orderV = 4;
    s.countU = s.countV = 12;
    for (auto* k : {&s.knotsU, &s.knotsV}) {
        *k = {0, 0, 0, 0};
        for (int i = 1; i <= 8; ++i) k->push_back(i / 9.0);
        k->insert(k->end(), {1, 1, 1, 1});
    }
    for (int j = 0; j < 12; ++j)
        for (int i = 0; i < 12; ++i) s.points.push_back({i / 11.0, j / 11.0, 0.1 * std::sin(i * 0.5) * std::cos(j * 0.4)});
    const Patch p = patchOf(s, "dense");
    FlattenOptions coarse;
    coarse.gridCells = 3;  // 16 samples for 144 control points
    const FlattenResult r = flattenPatch(p, coarse);
    const FitResult fit = fitTextureSurface(p, r);
    for (const auto& t : fit.texture.points) CHECK(std::isfinite(t.norm()));
    CHECK(fit.maxError < 1e-3);
    CHECK(autoGridCells(s, 0, true) == 16);
    NurbsSurface big = s;
    big.countU = 30;
    CHECK(autoGridCells(big, 0, true) == 34);
}

TEST_CASE("the texture NURBS keeps the patch's orders, knots and weights", "[fit]") {
    const Patch p = patchOf(rationalPlane(), "plane");
    const FitResult f = fitTextureSurface(p, flattenPatch(p));
    CHECK(f.texture.orderU == p.surface.orderU);
    CHECK(f.texture.knotsV == p.surface.knotsV);
    CHECK(f.texture.weights == p.surface.weights);
    CHECK(f.maxError < 1e-6);
}

TEST_CASE("the fit inserts knots in both directions where the patch's own cannot follow its flattening", "[fit]") {
    // A torus piece: rational quadratic arcs both ways, whose arc-length parameterisation is
    // not rational of degree 2, so its own knots miss the flattening in u and in v.
    const Patch p = patchOf(torusPatch(), "torus");
    const FlattenResult flat = flattenPatch(p);
    FitOptions own;
    own.refine = false;
    const FitResult plain = fitTextureSurface(p, flat, own), refined = fitTextureSurface(p, flat);
    CHECK(plain.insertedKnotsU + plain.insertedKnotsV == 0);
    CHECK(plain.texture.knotsU == p.surface.knotsU);
    CHECK(plain.texture.knotsV == p.surface.knotsV);
    REQUIRE(plain.maxError > FitOptions{}.tolerance);  // the patch's own knots do not reach the target
    CHECK(refined.insertedKnotsU > 0);
    CHECK(refined.insertedKnotsV > 0);
    INFO("own knots " << plain.maxError << ", refined " << refined.maxError << " (" << refined.insertedKnotsU << " + "
                      << refined.insertedKnotsV << " knots)");
    // Its rounds halve the spans that miss the target: the error falls by orders of
    // magnitude (0.019 to 7.4e-5 here), ending within twice the target after the last round.
    CHECK(refined.maxError < 0.01 * plain.maxError);
    CHECK(refined.maxError <= 2.0 * FitOptions{}.tolerance);
    // The patch's orders, and a superset of its knots (each as often), on the same rational
    // denominator: the texture's weights are the patch's under the inserted knots.
    CHECK(refined.texture.orderU == p.surface.orderU);
    CHECK(refined.texture.orderV == p.surface.orderV);
    CHECK(refined.texture.knotsU.size() == p.surface.knotsU.size() + refined.insertedKnotsU);
    CHECK(refined.texture.knotsV.size() == p.surface.knotsV.size() + refined.insertedKnotsV);
    for (bool alongU : {true, false}) {
        const auto& own = alongU ? p.surface.knotsU : p.surface.knotsV;
        const auto& got = alongU ? refined.texture.knotsU : refined.texture.knotsV;
        for (double k : own)
            CHECK(std::count(got.begin(), got.end(), k) >= std::count(own.begin(), own.end(), k));
    }
    // Σ N N w of both: with control points 1/w a NURBS evaluates to 1 / Σ N N w.
    auto reciprocal = [](NurbsSurface s) {
        for (std::size_t k = 0; k < s.points.size(); ++k) s.points[k] = Eigen::Vector3d(1.0 / s.weights[k], 0, 0);
        return s;
    };
    NurbsSurface grown = p.surface;
    grown.knotsU = refined.texture.knotsU;
    grown.knotsV = refined.texture.knotsV;
    grown.countU = refined.texture.countU;
    grown.countV = refined.texture.countV;
    grown.weights = refined.texture.weights;
    grown.points.assign(grown.weights.size(), Eigen::Vector3d::Zero());
    const NurbsSurface a = reciprocal(p.surface), b = reciprocal(grown);
    const auto du = p.surface.domainU(), dv = p.surface.domainV();
    for (double u : {0.1, 0.37, 0.5, 0.81})
        for (double v : {0.05, 0.44, 0.93}) {
            const double uu = du[0] + u * (du[1] - du[0]), vv = dv[0] + v * (dv[1] - dv[0]);
            CHECK(b.evaluatePoint(uu, vv).x() == Approx(a.evaluatePoint(uu, vv).x()).epsilon(1e-12));
        }
}

TEST_CASE("the Newton solver reaches the paper solver's energy on the fixtures", "[flatten]") {
    FlattenOptions paper, newton;
    paper.solver = FlattenSolver::Paper;
    paper.preventFoldovers = newton.preventFoldovers = false;
    for (const NurbsSurface& s : {sphereOctant(), torusPatch(), saddle(), warpedPlane(1, 2), conePatch()}) {
        const Patch p = patchOf(s, "fixture");
        const FlattenResult fast = flattenPatch(p, newton), slow = flattenPatch(p, paper);
        INFO("Newton " << fast.energy << " paper " << slow.energy);
        CHECK(fast.energy <= slow.energy * (1 + 1e-9) + 1e-24);
    }
}

TEST_CASE("regression: a pole cell of zero area is not counted as a fold-over", "[flatten]") {
    // The demo's base disc flattens exactly (energy ~1e-28); its pole cells have two
    // coincident vertices, whose rounding-level negative area was once counted as a flip.
    const Model m = demoModel();
    const FlattenResult r = flattenPatch(m.patches[4]);
    CHECK(r.energy < 1e-20);
    CHECK(r.foldovers == 0);
}

// refineStretched flattens a patch again on finer grids; each starts from the last.
TEST_CASE("a finer grid started from a coarser flattening reaches the same energy in fewer steps", "[flatten]") {
    for (Patch p : {patchOf(torusPatch(), "torus"), patchOf(saddle(), "saddle"), demoModel().patches[5]}) {
        for (bool reversed : {false, true}) {
            p.reversed = reversed;
            INFO(p.name << (reversed ? " reversed" : ""));
            FlattenOptions coarse, fine;
            coarse.gridCells = 16;
            fine.gridCells = 32;
            const FlattenResult c = flattenPatch(p, coarse);
            const FlattenResult cold = flattenPatch(p, fine), warm = flattenPatch(p, fine, c);
            REQUIRE(cold.converged);
            CHECK(warm.converged);
            CHECK(warm.foldovers == 0);
            CHECK(warm.orientation == cold.orientation);
            CHECK(warm.energy == Approx(cold.energy).epsilon(1e-6).margin(1e-12));
            CHECK(warm.iterations <= cold.iterations);
            if (p.name == "torus") CHECK(warm.iterations < cold.iterations);
            // Where the two grids share a vertex the start is the coarser flattening itself:
            // the result stays near it, not in a mirror or a turn of it.
            double far = 0.0;
            for (int j = 0; j <= 16; ++j)
                for (int i = 0; i <= 16; ++i) {
                    const int vc = j * 17 + i, vf = 2 * j * 33 + 2 * i;
                    if (c.active[vc] && warm.active[vf]) far = std::max(far, (warm.flat[vf] - c.flat[vc]).norm());
                }
            CHECK(far < 0.05);
        }
    }
    // A grid over another domain is not a start: the patch starts as on its own.
    Patch q = patchOf(saddle(), "quarter");
    TrimLoop loop;
    loop.curves.push_back(NurbsCurve2::polyline({{0, 0}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}, {0, 0}}));
    q.trims.push_back(loop);
    FlattenOptions fine;
    fine.gridCells = 32;
    const FlattenResult own = flattenPatch(q, fine), other = flattenPatch(q, fine, flattenPatch(patchOf(saddle(), "s")));
    CHECK(other.flat == own.flat);
}
