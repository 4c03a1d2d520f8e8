#include "nurbs_atlas/subd.h"

#include "nurbs_atlas/run_context.h"
#include "nurbs_atlas/shapes.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace nurbs_atlas {

namespace {

using namespace OpenSubdiv;

/// A point for OpenSubdiv's primvar interpolation.
struct Vertex {
    double p[3] = {0.0, 0.0, 0.0};
    void Clear(void* = nullptr) { p[0] = p[1] = p[2] = 0.0; }
    void AddWithWeight(const Vertex& s, double w) {
        for (int k = 0; k < 3; ++k) p[k] += w * s.p[k];
    }
};

[[noreturn]] void fail(int face, const std::string& field, const std::string& expected, const std::string& found) {
    throw InvalidInput({Problem{-1, face >= 0 ? "face " + std::to_string(face) : std::string(), field, expected, found}});
}

void validateMesh(const SubdMesh& m) {
    const int nv = static_cast<int>(m.vertices.size());
    if (m.faceSizes.empty()) fail(-1, "mesh.faces", "at least one face", "none");
    for (int v = 0; v < nv; ++v)
        if (!m.vertices[v].allFinite())
            fail(-1, "mesh.vertices[" + std::to_string(v) + "]", "finite coordinates", "NaN or Inf");
    long offset = 0;
    for (int f = 0; f < static_cast<int>(m.faceSizes.size()); ++f) {
        const int n = m.faceSizes[f];
        if (n < 3) fail(f, "faceSizes", "at least 3 vertices", std::to_string(n));
        if (offset + n > static_cast<long>(m.faceVertices.size()))
            fail(f, "faceVertices", std::to_string(offset + n) + " indices in all", std::to_string(m.faceVertices.size()));
        for (int k = 0; k < n; ++k) {
            const int v = m.faceVertices[offset + k];
            if (v < 0 || v >= nv)
                fail(f, "faceVertices[" + std::to_string(k) + "]", "a vertex index in [0, " + std::to_string(nv) + ")",
                     std::to_string(v));
            for (int j = 0; j < k; ++j)
                if (m.faceVertices[offset + j] == v)
                    fail(f, "faceVertices", "distinct vertices", "vertex " + std::to_string(v) + " twice");
        }
        offset += n;
    }
    if (m.creaseEdges.size() != m.creaseSharpness.size())
        fail(-1, "creaseSharpness", std::to_string(m.creaseEdges.size()) + " values (one per crease edge)",
             std::to_string(m.creaseSharpness.size()));
    for (std::size_t k = 0; k < m.creaseEdges.size(); ++k)
        for (int v : m.creaseEdges[k])
            if (v < 0 || v >= nv)
                fail(-1, "creaseEdges[" + std::to_string(k) + "]", "vertex indices in [0, " + std::to_string(nv) + ")",
                     std::to_string(v));
    if (m.cornerVertices.size() != m.cornerSharpness.size())
        fail(-1, "cornerSharpness", std::to_string(m.cornerVertices.size()) + " values", std::to_string(m.cornerSharpness.size()));
}

/// OpenSubdiv's limit surface of a mesh: refiner, patch table, points, patch map.
struct Limit {
    std::unique_ptr<Far::TopologyRefiner> refiner;
    std::unique_ptr<Far::PatchTable> table;
    std::unique_ptr<Far::PatchMap> map;
    std::vector<Vertex> points;

    Eigen::Vector3d evaluate(int ptexFace, double u, double v) const {
        const Far::PatchTable::PatchHandle* h = map->FindPatch(ptexFace, u, v);
        if (!h) return Eigen::Vector3d::Constant(std::nan(""));
        double w[20];
        table->EvaluateBasis(*h, u, v, w);
        const Far::ConstIndexArray cvs = table->GetPatchVertices(*h);
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        for (int k = 0; k < cvs.size(); ++k)
            p += w[k] * Eigen::Vector3d(points[cvs[k]].p[0], points[cvs[k]].p[1], points[cvs[k]].p[2]);
        return p;
    }
};

Limit buildLimit(const SubdMesh& m, const SubdOptions& o) {
    validateMesh(m);
    Far::TopologyDescriptor desc;
    desc.numVertices = static_cast<int>(m.vertices.size());
    desc.numFaces = static_cast<int>(m.faceSizes.size());
    desc.numVertsPerFace = m.faceSizes.data();
    desc.vertIndicesPerFace = m.faceVertices.data();
    std::vector<int> creasePairs;
    std::vector<float> creaseWeights, cornerWeights;
    for (std::size_t k = 0; k < m.creaseEdges.size(); ++k) {
        if (!(m.creaseSharpness[k] > 0.0)) continue;
        creasePairs.push_back(m.creaseEdges[k][0]);
        creasePairs.push_back(m.creaseEdges[k][1]);
        creaseWeights.push_back(static_cast<float>(m.creaseSharpness[k]));
    }
    desc.numCreases = static_cast<int>(creaseWeights.size());
    desc.creaseVertexIndexPairs = creasePairs.data();
    desc.creaseWeights = creaseWeights.data();
    for (double s : m.cornerSharpness) cornerWeights.push_back(static_cast<float>(s));
    desc.numCorners = static_cast<int>(cornerWeights.size());
    desc.cornerVertexIndices = m.cornerVertices.data();
    desc.cornerWeights = cornerWeights.data();

    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(o.sharpBoundaryCorners ? Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER
                                                           : Sdc::Options::VTX_BOUNDARY_EDGE_ONLY);
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    Limit L;
    L.refiner.reset(Factory::Create(desc, Factory::Options(Sdc::SCHEME_CATMARK, sdc)));
    if (!L.refiner) fail(-1, "mesh", "a topology OpenSubdiv accepts", "rejected by OpenSubdiv");
    Far::PatchTableFactory::Options po(static_cast<unsigned>(std::clamp(o.isolationLevel, 1, 8)));
    po.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_BSPLINE_BASIS);
    po.SetPatchPrecision<double>();
    po.useInfSharpPatch = true;
    L.refiner->RefineAdaptive(po.GetRefineAdaptiveOptions());
    L.table.reset(Far::PatchTableFactory::Create(*L.refiner, po));
    const int refined = L.refiner->GetNumVerticesTotal();
    L.points.resize(refined + L.table->GetNumLocalPoints());
    for (std::size_t v = 0; v < m.vertices.size(); ++v)
        for (int k = 0; k < 3; ++k) L.points[v].p[k] = m.vertices[v][k];
    Far::PrimvarRefinerReal<double> primvar(*L.refiner);
    Vertex* src = L.points.data();
    for (int level = 1; level <= L.refiner->GetMaxLevel(); ++level) {
        Vertex* dst = src + L.refiner->GetLevel(level - 1).GetNumVertices();
        primvar.Interpolate(level, src, dst);
        src = dst;
    }
    // The end caps' local points. (ComputeLocalPointValues() would use the float stencils
    // whatever the patch precision: ask for the double table itself.)
    if (L.table->GetNumLocalPoints() > 0)
        L.table->GetLocalPointStencilTable<double>()->UpdateValues(L.points.data(), L.points.data() + refined);
    L.map = std::make_unique<Far::PatchMap>(*L.table);
    return L;
}

/// Clamped uniform cubic knots over [0, 1] with `spans` spans.
std::vector<double> uniformKnots(int spans) {
    std::vector<double> k(4, 0.0);
    for (int i = 1; i < spans; ++i) k.push_back(static_cast<double>(i) / spans);
    k.insert(k.end(), 4, 1.0);
    return k;
}

}  // namespace

namespace {
void addMeshTopology(SubdModel& out, const SubdMesh& mesh, const std::vector<int>& firstPatch);
}  // namespace

SubdModel subdivisionModel(const SubdMesh& mesh, const SubdOptions& options) {
    const Limit L = buildLimit(mesh, options);
    const Far::PtexIndices ptex(*L.refiner);
    const int nPtex = ptex.GetNumFaces();
    // Spans per ptex face: 2^(depth) of its deepest patch (a non-quad's corner
    // faces start one level down).
    std::vector<int> depth(nPtex, 0);
    for (int a = 0; a < L.table->GetNumPatchArrays(); ++a)
        for (int i = 0; i < L.table->GetNumPatches(a); ++i) {
            const Far::PatchParam pp = L.table->GetPatchParam(a, i);
            const int d = pp.GetDepth() - (pp.NonQuadRoot() ? 1 : 0);
            depth[pp.GetFaceId()] = std::max(depth[pp.GetFaceId()], d);
        }
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (const auto& v : mesh.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    const double diag = std::max((hi - lo).norm(), 1e-300);

    SubdModel out;
    out.model.patches.resize(nPtex);
    out.baseFace.assign(nPtex, -1);
    out.corner.assign(nPtex, -1);
    const int nf = static_cast<int>(mesh.faceSizes.size());
    for (int f = 0; f < nf; ++f) {
        const int first = ptex.GetFaceId(f);
        const int n = mesh.faceSizes[f];
        for (int k = 0; k < (n == 4 ? 1 : n); ++k) {
            out.baseFace[first + k] = f;
            out.corner[first + k] = n == 4 ? -1 : k;
        }
    }
    // The basis at the samples and its least-squares inverse, per span count.
    auto samplesOf = [](int spans) { return 4 * spans + 1; };
    std::map<int, Eigen::MatrixXd> pinvOf;  // spans -> (BᵀB)⁻¹Bᵀ
    for (int f = 0; f < nPtex; ++f) {
        const int spans = 1 << depth[f];
        if (spans > 1) ++out.irregularFaces;
        if (pinvOf.count(spans)) continue;
        const int S = samplesOf(spans), nc = spans + 3;
        const std::vector<double> knots = uniformKnots(spans);
        Eigen::MatrixXd B = Eigen::MatrixXd::Zero(S, nc);
        BasisValues bv;
        for (int i = 0; i < S; ++i) {
            evaluateBasis(knots, 4, nc, static_cast<double>(i) / (S - 1), 0, bv);
            for (int k = 0; k < 4; ++k) B(i, bv.span - 3 + k) = bv.values[0][k];
        }
        pinvOf.emplace(spans, (B.transpose() * B).ldlt().solve(B.transpose()));
    }
    // Fit every ptex face in parallel (OpenSubdiv's table and map are only read).
    std::vector<double> fitError(nPtex, 0.0);
    parallelFor(nPtex, 0, nullptr, [&](int f) {
        const int spans = 1 << depth[f];
        const int S = samplesOf(spans), nc = spans + 3;
        const Eigen::MatrixXd& P = pinvOf.at(spans);
        Eigen::MatrixXd X[3];
        for (auto& x : X) x.resize(S, S);  // X(i, j): the limit at u = i/(S-1), v = j/(S-1)
        for (int j = 0; j < S; ++j)
            for (int i = 0; i < S; ++i) {
                const Eigen::Vector3d p = L.evaluate(f, static_cast<double>(i) / (S - 1), static_cast<double>(j) / (S - 1));
                for (int k = 0; k < 3; ++k) X[k](i, j) = p[k];
            }
        Patch patch;
        NurbsSurface& s = patch.surface;
        s.orderU = s.orderV = 4;
        s.countU = s.countV = nc;
        s.knotsU = s.knotsV = uniformKnots(spans);
        s.points.resize(nc * nc);
        for (int k = 0; k < 3; ++k) {
            const Eigen::MatrixXd C = P * X[k] * P.transpose();  // C(i, j): control point i along u, j along v
            for (int j = 0; j < nc; ++j)
                for (int i = 0; i < nc; ++i) s.points[j * nc + i][k] = C(i, j);
        }
        // The fit against OpenSubdiv between the samples.
        for (int j = 0; j + 1 < S; j += 2)
            for (int i = 0; i + 1 < S; i += 2) {
                const double u = (i + 0.5) / (S - 1), v = (j + 0.5) / (S - 1);
                fitError[f] = std::max(fitError[f], (s.evaluatePoint(u, v) - L.evaluate(f, u, v)).norm() / diag);
            }
        const int base = out.baseFace[f];
        patch.sourceId = base;
        patch.name = "face " + std::to_string(base) + (out.corner[f] >= 0 ? " corner " + std::to_string(out.corner[f]) : "");
        out.model.patches[f] = std::move(patch);
    });
    for (double e : fitError) out.maxFitError = std::max(out.maxFitError, e);
    std::vector<int> first(nf);
    for (int f = 0; f < nf; ++f) first[f] = ptex.GetFaceId(f);
    addMeshTopology(out, mesh, first);
    return out;
}

namespace {

/// Topology from the mesh: patches on one base edge, and the corner patches of one n-gon;
/// patches on open edges have free edges. `firstPatch[f]` is face f's first patch.
void addMeshTopology(SubdModel& out, const SubdMesh& mesh, const std::vector<int>& firstPatch) {
    const int nf = static_cast<int>(mesh.faceSizes.size());
    std::vector<int> faceStart(nf + 1, 0);
    for (int f = 0; f < nf; ++f) faceStart[f + 1] = faceStart[f] + mesh.faceSizes[f];
    std::map<std::pair<int, int>, std::vector<int>> edgePatches;
    for (int f = 0; f < nf; ++f) {
        const int n = mesh.faceSizes[f], first = firstPatch[f];
        for (int k = 0; k < n; ++k) {
            const int a = mesh.faceVertices[faceStart[f] + k], b = mesh.faceVertices[faceStart[f] + (k + 1) % n];
            auto& list = edgePatches[{std::min(a, b), std::max(a, b)}];
            if (n == 4) {
                list.push_back(first);
            } else {  // edge k runs from corner k to corner k+1: both corner patches touch it
                list.push_back(first + k);
                list.push_back(first + (k + 1) % n);
                out.model.addAdjacency(first + k, first + (k + 1) % n);
            }
        }
    }
    out.model.topologyKnown = true;
    for (const auto& [e, list] : edgePatches) {
        std::vector<int> ps = list;
        std::sort(ps.begin(), ps.end());
        ps.erase(std::unique(ps.begin(), ps.end()), ps.end());
        const std::vector<int> faces = [&] {
            std::vector<int> fs;
            for (int p : ps) fs.push_back(out.baseFace[p]);
            std::sort(fs.begin(), fs.end());
            fs.erase(std::unique(fs.begin(), fs.end()), fs.end());
            return fs;
        }();
        if (faces.size() == 1)
            for (int p : ps) out.model.patches[p].freeEdges = true;  // an open boundary edge
        for (std::size_t i = 0; i < ps.size(); ++i)
            for (std::size_t j = i + 1; j < ps.size(); ++j) out.model.addAdjacency(ps[i], ps[j]);
    }
    validateOrThrow(out.model);
}

}  // namespace

SubdModel facetedModel(const SubdMesh& mesh) {
    validateMesh(mesh);
    const int nf = static_cast<int>(mesh.faceSizes.size());
    std::vector<int> faceStart(nf + 1, 0), first(nf, 0);
    int count = 0;
    for (int f = 0; f < nf; ++f) {
        faceStart[f + 1] = faceStart[f] + mesh.faceSizes[f];
        first[f] = count;
        count += mesh.faceSizes[f] == 4 ? 1 : mesh.faceSizes[f];
    }
    SubdModel out;
    out.model.patches.resize(count);
    out.baseFace.assign(count, -1);
    out.corner.assign(count, -1);
    for (int f = 0; f < nf; ++f) {
        const int n = mesh.faceSizes[f];
        auto v = [&](int k) -> const Eigen::Vector3d& { return mesh.vertices[mesh.faceVertices[faceStart[f] + ((k % n) + n) % n]]; };
        if (n == 4) {  // u along the first edge, v along the last: the face's own orientation
            Patch& p = out.model.patches[first[f]];
            p.surface = bilinearSurface(v(0), v(1), v(3), v(2));
            p.sourceId = f;
            p.name = "face " + std::to_string(f);
            out.baseFace[first[f]] = f;
            continue;
        }
        // Another polygon: a quad at each corner (corner, next edge's middle, the centre,
        // previous edge's middle), as subdivision's first level splits it.
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        for (int k = 0; k < n; ++k) centre += v(k);
        centre /= n;
        for (int k = 0; k < n; ++k) {
            Patch& p = out.model.patches[first[f] + k];
            p.surface = bilinearSurface(v(k), 0.5 * (v(k) + v(k + 1)), 0.5 * (v(k - 1) + v(k)), centre);
            p.sourceId = f;
            p.name = "face " + std::to_string(f) + " corner " + std::to_string(k);
            out.baseFace[first[f] + k] = f;
            out.corner[first[f] + k] = k;
        }
    }
    addMeshTopology(out, mesh, first);
    return out;
}

std::vector<int> subdivisionSegments(const SubdModel& model, int level) {
    std::vector<int> out(model.corner.size());
    for (std::size_t p = 0; p < out.size(); ++p)
        out[p] = model.corner[p] < 0 ? (1 << std::max(level, 0)) : (level >= 1 ? 1 << (level - 1) : 1);
    return out;
}

std::vector<Eigen::Vector3d> subdivisionLimit(const SubdMesh& mesh, const std::vector<int>& ptexFace,
                                              const std::vector<Eigen::Vector2d>& uv, const SubdOptions& options) {
    const Limit L = buildLimit(mesh, options);
    std::vector<Eigen::Vector3d> out(ptexFace.size());
    for (std::size_t k = 0; k < ptexFace.size(); ++k) out[k] = L.evaluate(ptexFace[k], uv[k].x(), uv[k].y());
    return out;
}

SubdMesh readObjMesh(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw InvalidInput({Problem{-1, {}, path, "a readable OBJ file", "cannot open"}});
    SubdMesh m;
    std::string line;
    int lineNo = 0;
    auto bad = [&](const std::string& expected, const std::string& found) {
        throw InvalidInput({Problem{-1, {}, path + ":" + std::to_string(lineNo), expected, found}});
    };
    while (std::getline(in, line)) {
        ++lineNo;
        std::istringstream ls(line);
        std::string tag;
        if (!(ls >> tag)) continue;
        if (tag == "v") {
            Eigen::Vector3d p;
            if (!(ls >> p.x() >> p.y() >> p.z())) bad("v x y z", "'" + line + "'");
            m.vertices.push_back(p);
        } else if (tag == "f") {
            int n = 0;
            std::string tok;
            while (ls >> tok) {
                int idx = 0;
                try {
                    idx = std::stoi(tok.substr(0, tok.find('/')));
                } catch (const std::exception&) {
                    bad("vertex indices", "'" + tok + "'");
                }
                const int nv = static_cast<int>(m.vertices.size());
                const int v = idx < 0 ? nv + idx : idx - 1;
                if (idx == 0 || v < 0 || v >= nv)
                    bad("a vertex index in 1.." + std::to_string(nv) + " (or -1..-" + std::to_string(nv) + ")", tok);
                m.faceVertices.push_back(v);
                ++n;
            }
            if (n < 3) bad("a face of at least 3 vertices", std::to_string(n));
            m.faceSizes.push_back(n);
        }
    }
    if (m.faceSizes.empty()) throw InvalidInput({Problem{-1, {}, path, "an OBJ mesh with faces", "no face"}});
    return m;
}

SubdMesh subdCube() {
    SubdMesh m;
    for (int z : {-1, 1})
        for (int y : {-1, 1})
            for (int x : {-1, 1}) m.vertices.emplace_back(x, y, z);
    // Counter-clockwise seen from outside.
    const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
        m.faceSizes.push_back(4);
        m.faceVertices.insert(m.faceVertices.end(), f, f + 4);
    }
    return m;
}

}  // namespace nurbs_atlas
