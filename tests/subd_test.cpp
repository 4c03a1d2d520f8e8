// Subdivision surfaces through OpenSubdiv: analytic exactness on a regular mesh, the
// cube's limit against OpenSubdiv's own evaluation, open boundaries, creases, errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "fixtures.h"
#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/subd.h"
#include "nurbs_atlas/tessellate.h"

using namespace nurbs_atlas;

namespace {

/// A torus of n × m quads: every vertex has valence 4, so the limit surface is
/// uniform bicubic B-spline everywhere, one Bezier patch per face.
SubdMesh quadTorus(int n, int m, double R = 3.0, double r = 1.0) {
    SubdMesh mesh;
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < n; ++i) {
            const double a = 2.0 * M_PI * i / n, b = 2.0 * M_PI * j / m;
            mesh.vertices.emplace_back((R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a),
                                       r * std::sin(b));
        }
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < n; ++i) {
            const int i1 = (i + 1) % n, j1 = (j + 1) % m;
            mesh.faceSizes.push_back(4);
            for (int v : {j * n + i, j * n + i1, j1 * n + i1, j1 * n + i}) mesh.faceVertices.push_back(v);
        }
    return mesh;
}

/// A grid of nx × ny quads in the plane z = f(x, y): an open boundary all round.
SubdMesh bentGrid(int nx, int ny) {
    SubdMesh mesh;
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            const double x = static_cast<double>(i) / nx, y = static_cast<double>(j) / ny;
            mesh.vertices.emplace_back(x, y, 0.2 * std::sin(3.0 * x) * std::cos(2.0 * y));
        }
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            mesh.faceSizes.push_back(4);
            for (int v : {j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i})
                mesh.faceVertices.push_back(v);
        }
    return mesh;
}

/// Largest distance between our patches and OpenSubdiv's limit at an 11 × 11 grid per patch.
double limitError(const SubdMesh& mesh, const SubdModel& sm) {
    std::vector<int> faces;
    std::vector<Eigen::Vector2d> uv;
    for (std::size_t p = 0; p < sm.model.patches.size(); ++p)
        for (int j = 0; j <= 10; ++j)
            for (int i = 0; i <= 10; ++i) {
                faces.push_back(static_cast<int>(p));
                uv.emplace_back(i / 10.0, j / 10.0);
            }
    const auto ref = subdivisionLimit(mesh, faces, uv);
    double worst = 0.0;
    for (std::size_t k = 0; k < faces.size(); ++k)
        worst = std::max(worst, (sm.model.patches[faces[k]].surface.evaluatePoint(uv[k].x(), uv[k].y()) - ref[k]).norm());
    return worst;
}

}  // namespace

TEST_CASE("a regular quad mesh's limit is one exact bicubic patch per face", "[subd]") {
    const SubdMesh torus = quadTorus(8, 6);
    const SubdModel sm = subdivisionModel(torus);
    REQUIRE(sm.model.patches.size() == 48);
    CHECK(sm.irregularFaces == 0);
    for (const Patch& p : sm.model.patches) {
        CHECK(p.surface.countU == 4);
        CHECK(p.surface.countV == 4);
        CHECK(p.surface.orderU == 4);
    }
    CHECK(sm.maxFitError < 1e-12);
    CHECK(limitError(torus, sm) < 1e-12);
    // Closed and manifold: every patch has its four neighbours, nothing is free.
    CHECK(sm.model.topologyKnown);
    CHECK(sm.model.adjacency.size() == 48 * 4 / 2);
    for (const Patch& p : sm.model.patches) CHECK_FALSE(p.freeEdges);
}

TEST_CASE("the cube: irregular vertices refined, the limit within the fit's bound, a clean atlas", "[subd]") {
    const SubdMesh cube = subdCube();
    const SubdModel sm = subdivisionModel(cube);
    REQUIRE(sm.model.patches.size() == 6);
    CHECK(sm.irregularFaces == 6);  // every face touches valence-3 vertices
    CHECK(sm.model.patches[0].surface.countU == 4 + 3);  // 2^2 spans at isolation level 2
    CHECK(sm.maxFitError < 1e-3);
    CHECK(limitError(cube, sm) < 2e-3 * std::sqrt(12.0));
    // Symmetry: the limit of the cube is symmetric; the face centre lies at the same distance everywhere.
    std::vector<double> centre;
    for (const Patch& p : sm.model.patches) centre.push_back(p.surface.evaluatePoint(0.5, 0.5).norm());
    for (double d : centre) CHECK(d == Approx(centre[0]).epsilon(1e-9));
    // The cube's limit is a closed, rounded surface: within a 10 % tolerance its six faces stay
    // apart; within 30 % they sew into fewer charts.
    AtlasOptions o;
    o.charts.threshold = 0.3;
    const AtlasResult atlas = buildAtlas(sm.model, o);
    const UvCheck c = checkAtlasMesh(atlas, atlasMeshOf(tessellateUniform(sm.model, subdivisionSegments(sm, 3)), sm.model, atlas));
    INFO("charts " << atlas.charts.size() << ", L2 " << atlas.overall.l2Stretch << ", overlaps " << c.overlapsWithinCharts
                   << ", flipped " << c.flipped << ", gap " << c.maxSeamGap);
    CHECK(atlas.charts.size() < 6);
    CHECK(c.overlapsWithinCharts == 0);
    CHECK(c.overlapsBetweenCharts == 0);
    CHECK(c.flipped == 0);
    CHECK(c.maxSeamGap <= 1e-3);
}

TEST_CASE("an open grid: free boundary edges, exact interior, one sewn atlas", "[subd]") {
    const SubdMesh grid = bentGrid(4, 3);
    const SubdModel sm = subdivisionModel(grid);
    REQUIRE(sm.model.patches.size() == 12);
    int free = 0;
    for (const Patch& p : sm.model.patches) free += p.freeEdges;
    CHECK(free == 10);  // every face but the two inner ones touches the boundary
    CHECK(limitError(grid, sm) < 1e-6);
    const AtlasResult atlas = buildAtlas(sm.model);
    const UvCheck c = checkAtlasMesh(atlas, atlasMeshOf(tessellateUniform(sm.model, 8), sm.model, atlas));
    CHECK(c.overlapsWithinCharts == 0);
    CHECK(c.overlapsBetweenCharts == 0);
    CHECK(c.flipped == 0);
    CHECK(atlas.charts.size() < sm.model.patches.size());
}

TEST_CASE("UVs at one limit point are the same at subdivision levels 1, 2 and 3", "[subd]") {
    const SubdModel sm = subdivisionModel(subdCube());
    const AtlasResult atlas = buildAtlas(sm.model);
    std::map<std::tuple<int, long, long>, Eigen::Vector2d> first;
    double worst = 0.0;
    int shared = 0;
    for (int level : {1, 2, 3}) {
        const AtlasMesh m = atlasMeshOf(tessellateUniform(sm.model, subdivisionSegments(sm, level)), sm.model, atlas);
        for (std::size_t v = 0; v < m.mesh.positions.size(); ++v) {
            const auto key = std::make_tuple(m.mesh.vertexPatch[v], std::lround(m.mesh.parameters[v].x() * 4096),
                                             std::lround(m.mesh.parameters[v].y() * 4096));
            auto [it, added] = first.emplace(key, m.uvs[v]);
            if (!added) {
                worst = std::max(worst, (it->second - m.uvs[v]).norm());
                ++shared;
            }
        }
    }
    CHECK(shared >= 6 * 9 * 2);
    CHECK(worst <= 1e-12);
}

TEST_CASE("a crease keeps the limit on the creased edge", "[subd]") {
    SubdMesh cube = subdCube();
    // The four edges of the top face z = 1, infinitely sharp: the limit keeps them straight.
    const int top[4] = {4, 5, 7, 6};
    for (int k = 0; k < 4; ++k) {
        cube.creaseEdges.push_back({top[k], top[(k + 1) % 4]});
        cube.creaseSharpness.push_back(10.0);
    }
    const SubdModel smooth = subdivisionModel(subdCube()), sharp = subdivisionModel(cube);
    // The top face patch (face 1) reaches z = 1 along its boundary only when creased.
    const auto& s = sharp.model.patches[1].surface;
    const auto& m = smooth.model.patches[1].surface;
    CHECK(s.evaluatePoint(0.5, 0.0).z() == Approx(1.0).margin(1e-3));
    CHECK(m.evaluatePoint(0.5, 0.0).z() < 0.95);
}

TEST_CASE("bad meshes give a clear error naming the face or field", "[subd]") {
    SubdMesh m = subdCube();
    m.faceVertices[5] = 99;
    try {
        subdivisionModel(m);
        FAIL("expected InvalidInput");
    } catch (const InvalidInput& e) {
        const std::string msg = e.what();
        CHECK(msg.find("face 1") != std::string::npos);
        CHECK(msg.find("99") != std::string::npos);
    }
    m = subdCube();
    m.faceSizes[0] = 2;
    CHECK_THROWS_AS(subdivisionModel(m), InvalidInput);
    m = subdCube();
    m.vertices[0].x() = std::nan("");
    CHECK_THROWS_WITH(subdivisionModel(m), Catch::Contains("NaN"));
    CHECK_THROWS_AS(subdivisionModel(SubdMesh{}), InvalidInput);
    // OBJ: faces with v/vt/vn and negative indices; a broken line named.
    const auto path = (std::filesystem::temp_directory_path() / "nurbs_atlas_quad.obj").string();
    {
        std::ofstream f(path);
        f << "# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 -2/1 -1/1\n";
    }
    const SubdMesh q = readObjMesh(path);
    CHECK(q.vertices.size() == 4);
    CHECK(q.faceVertices == std::vector<int>{0, 1, 2, 3});
    {
        std::ofstream f(path);
        f << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
    }
    CHECK_THROWS_WITH(readObjMesh(path), Catch::Contains(":3"));
    std::filesystem::remove(path);
}

TEST_CASE("subdivision models and their atlases are identical run to run and for any thread count", "[subd]") {
    const SubdMesh torus = quadTorus(6, 4);
    SubdMesh mesh = subdCube();
    const SubdModel a = subdivisionModel(mesh), b = subdivisionModel(mesh);
    for (std::size_t p = 0; p < a.model.patches.size(); ++p)
        CHECK(a.model.patches[p].surface.points == b.model.patches[p].surface.points);
    AtlasOptions o;
    o.charts.strictness = Strictness::Weak;
    CHECK(fixtures::sameAtlasWithOneAndTwoThreads(a.model, o));
    CHECK(fixtures::sameAtlasWithOneAndTwoThreads(subdivisionModel(torus).model));
}

TEST_CASE("a mesh as it is: a bilinear patch per quad, a quad per corner of other faces, their topology", "[subd]") {
    SubdMesh m;
    // A unit square and a triangle on its right edge.
    m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0.5, 0}};
    m.faceSizes = {4, 3};
    m.faceVertices = {0, 1, 2, 3, 1, 4, 2};
    const SubdModel f = facetedModel(m);
    REQUIRE(f.model.patches.size() == 4);
    CHECK(f.baseFace == std::vector<int>{0, 1, 1, 1});
    CHECK(f.corner == std::vector<int>{-1, 0, 1, 2});
    const NurbsSurface& q = f.model.patches[0].surface;
    CHECK(q.orderU == 2);
    CHECK(q.orderV == 2);
    // The quad exactly: its corners, and the point in the middle.
    CHECK((q.evaluatePoint(0, 0) - m.vertices[0]).norm() < 1e-15);
    CHECK((q.evaluatePoint(1, 0) - m.vertices[1]).norm() < 1e-15);
    CHECK((q.evaluatePoint(1, 1) - m.vertices[2]).norm() < 1e-15);
    CHECK((q.evaluatePoint(0.5, 0.5) - Eigen::Vector3d(0.5, 0.5, 0)).norm() < 1e-15);
    // Its normal as the face's (counter-clockwise: +z).
    const SurfacePoint sp = q.evaluate(0.5, 0.5, 1);
    CHECK(sp.du.cross(sp.dv).z() > 0);
    // The triangle's corner patches meet at its centre; their areas add up to the triangle's.
    const Eigen::Vector3d centre = (m.vertices[1] + m.vertices[4] + m.vertices[2]) / 3.0;
    double area = 0.0;
    for (int p = 1; p <= 3; ++p) {
        const NurbsSurface& s = f.model.patches[p].surface;
        CHECK((s.evaluatePoint(1, 1) - centre).norm() < 1e-15);
        const SurfacePoint c = s.evaluate(0.5, 0.5, 1);
        CHECK(c.du.cross(c.dv).z() > 0);
        area += c.du.cross(c.dv).norm();  // a planar bilinear patch: area = |S_u × S_v| at the middle
    }
    CHECK(area == Approx(0.5));
    // Shared edges are adjacency: the quad with the corner patches on edge 1-2, the corners with each other.
    CHECK(f.model.topologyKnown);
    auto adjacent = [&](int a, int b) {
        for (const auto& e : f.model.adjacency)
            if ((e.first == a && e.second == b) || (e.first == b && e.second == a)) return true;
        return false;
    };
    CHECK(adjacent(0, 1));
    CHECK(adjacent(0, 3));
    CHECK(adjacent(1, 2));
    CHECK(!adjacent(0, 2));
    // A broken mesh is refused as by subdivisionModel, naming the face.
    m.faceVertices[5] = 9;
    CHECK_THROWS_WITH(facetedModel(m), Catch::Contains("face 1"));
}
