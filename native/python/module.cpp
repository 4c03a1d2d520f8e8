// Python bindings of NURBS Atlas: conversion and validation only, no algorithms.
// Arrays are float64/int32 numpy arrays; nothing loops over elements in Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/options.h"
#include "nurbs_atlas/io_bpt.h"
#ifdef NURBS_ATLAS_HAS_CAD
#include "nurbs_atlas/cad.h"
#endif
#ifdef NURBS_ATLAS_HAS_SUBD
#include "nurbs_atlas/subd.h"
#endif
#include "nurbs_atlas/pattern.h"
#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/model_io.h"
#include "nurbs_atlas/texture_fit.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

namespace py = pybind11;
using namespace nurbs_atlas;

namespace {

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IArray = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

[[noreturn]] void shapeError(const std::string& what, const std::string& expected, const py::array& a) {
    std::ostringstream s;
    s << "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
    s << (a.ndim() == 1 ? ",)" : ")");
    throw InvalidInput({Problem{-1, {}, what, "an array of shape " + expected, "shape " + s.str()}});
}

/// Checks that `a` is (rows, cols) — rows < 0 means any — and returns rows.
py::ssize_t requireShape(const DArray& a, const std::string& what, py::ssize_t rows, py::ssize_t cols) {
    const std::string expected =
        "(" + (rows < 0 ? std::string("n") : std::to_string(rows)) + ", " + std::to_string(cols) + ")";
    if (a.ndim() != 2 || a.shape(1) != cols || (rows >= 0 && a.shape(0) != rows)) shapeError(what, expected, a);
    return a.shape(0);
}

std::vector<double> toVector(const DArray& a, const std::string& what) {
    if (a.ndim() != 1) shapeError(what, "(n,)", a);
    return std::vector<double>(a.data(), a.data() + a.shape(0));
}

DArray matrix(py::ssize_t rows, py::ssize_t cols) { return DArray({rows, cols}); }

DArray fromVector(const std::vector<double>& v) {
    DArray a(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
}

NurbsSurface makeSurface(int orderU, int orderV, const DArray& knotsU, const DArray& knotsV, const DArray& points,
                         const py::object& weights) {
    if (points.ndim() != 3 || points.shape(2) != 3) shapeError("points", "(count_v, count_u, 3)", points);
    NurbsSurface s;
    s.orderU = orderU;
    s.orderV = orderV;
    s.countV = static_cast<int>(points.shape(0));
    s.countU = static_cast<int>(points.shape(1));
    s.knotsU = toVector(knotsU, "knots_u");
    s.knotsV = toVector(knotsV, "knots_v");
    const double* p = points.data();
    s.points.resize(static_cast<std::size_t>(s.countU) * s.countV);
    for (std::size_t k = 0; k < s.points.size(); ++k) s.points[k] = Eigen::Vector3d(p[3 * k], p[3 * k + 1], p[3 * k + 2]);
    if (!weights.is_none()) {
        DArray w = weights.cast<DArray>();
        if (w.ndim() != 2 || w.shape(0) != s.countV || w.shape(1) != s.countU)
            shapeError("weights", "(" + std::to_string(s.countV) + ", " + std::to_string(s.countU) + ")", w);
        s.weights.assign(w.data(), w.data() + w.size());
    }
    s.validate();
    return s;
}

NurbsCurve2 makeCurve(int order, const DArray& knots, const DArray& points, const py::object& weights) {
    NurbsCurve2 c;
    c.order = order;
    c.knots = toVector(knots, "knots");
    const py::ssize_t n = requireShape(points, "points", -1, 2);
    for (py::ssize_t i = 0; i < n; ++i) c.points.emplace_back(points.at(i, 0), points.at(i, 1));
    if (!weights.is_none()) c.weights = toVector(weights.cast<DArray>(), "weights");
    std::vector<Problem> problems;
    c.check("curve", problems);
    if (!problems.empty()) throw InvalidInput(std::move(problems));
    return c;
}

py::dict evaluateSurface(const NurbsSurface& s, const DArray& uv, int derivatives) {
    if (derivatives < 0 || derivatives > 2)
        throw InvalidInput({Problem{-1, {}, "derivatives", "0, 1 or 2", std::to_string(derivatives)}});
    const py::ssize_t n = requireShape(uv, "uv", -1, 2);
    DArray p = matrix(n, 3), du = matrix(n, 3), dv = matrix(n, 3), nrm = matrix(n, 3);
    DArray duu = matrix(n, 3), duv = matrix(n, 3), dvv = matrix(n, 3);
    {
        py::gil_scoped_release release;
        evaluateBatch(s, uv.data(), static_cast<std::size_t>(n), p.mutable_data(),
                      derivatives >= 1 ? du.mutable_data() : nullptr, derivatives >= 1 ? dv.mutable_data() : nullptr,
                      derivatives >= 2 ? duu.mutable_data() : nullptr, derivatives >= 2 ? duv.mutable_data() : nullptr,
                      derivatives >= 2 ? dvv.mutable_data() : nullptr, derivatives >= 1 ? nrm.mutable_data() : nullptr);
    }
    py::dict out;
    out["points"] = p;
    if (derivatives >= 1) {
        out["du"] = du;
        out["dv"] = dv;
        out["normals"] = nrm;
    }
    if (derivatives >= 2) {
        out["duu"] = duu;
        out["duv"] = duv;
        out["dvv"] = dvv;
    }
    return out;
}

DArray surfacePoints(const NurbsSurface& s) {
    DArray a({static_cast<py::ssize_t>(s.countV), static_cast<py::ssize_t>(s.countU), py::ssize_t(3)});
    double* d = a.mutable_data();
    for (std::size_t k = 0; k < s.points.size(); ++k)
        for (int c = 0; c < 3; ++c) d[3 * k + c] = s.points[k][c];
    return a;
}

DArray surfaceWeights(const NurbsSurface& s) {
    DArray a({static_cast<py::ssize_t>(s.countV), static_cast<py::ssize_t>(s.countU)});
    for (std::size_t k = 0; k < s.points.size(); ++k) a.mutable_data()[k] = s.weight(int(k % s.countU), int(k / s.countU));
    return a;
}

py::list problemList(const std::vector<Problem>& problems) {
    py::list out;
    for (const Problem& p : problems) {
        py::dict d;
        d["patch"] = p.patch;
        d["patch_name"] = p.patchName;
        d["field"] = p.field;
        d["expected"] = p.expected;
        d["found"] = p.found;
        d["message"] = p.message();
        out.append(d);
    }
    return out;
}

py::dict metricsDict(const DistortionMetrics& m) {
    py::dict d;
    d["l2_stretch"] = m.l2Stretch;
    d["linf_stretch"] = m.lInfStretch;
    d["area_mean"] = m.areaMean;
    d["area_max"] = m.areaMax;
    d["angle_mean"] = m.angleMean;
    d["angle_max"] = m.angleMax;
    d["area_3d"] = m.area3D;
    d["area_2d"] = m.area2D;
    d["foldovers"] = m.foldovers;
    d["degenerate"] = m.degenerate;
    d["area_histogram"] = m.areaHistogram.fraction;
    d["angle_histogram"] = m.angleHistogram.fraction;
    d["histogram_edges"] = std::vector<double>(m.areaHistogram.edges.begin(), m.areaHistogram.edges.end() - 1);
    return d;
}

DArray points2(const std::vector<Eigen::Vector2d>& pts, int rows, int cols) {
    DArray a({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols), py::ssize_t(2)});
    for (std::size_t k = 0; k < pts.size(); ++k) {
        a.mutable_data()[2 * k] = pts[k].x();
        a.mutable_data()[2 * k + 1] = pts[k].y();
    }
    return a;
}

FlattenOptions flattenOptionsFrom(int gridCells, const std::string& solver, int diagonals, bool preventFoldovers) {
    FlattenOptions o;
    o.gridCells = gridCells;
    o.solver = parseSolver(solver);
    if (diagonals < 0 || diagonals > 2) throw InvalidInput({Problem{-1, {}, "diagonals", "0, 1 or 2", std::to_string(diagonals)}});
    o.diagonals = static_cast<Diagonals>(diagonals);
    o.preventFoldovers = preventFoldovers;
    return o;
}

/// A list of texture NURBS (one per patch) that can be evaluated at many (u,v):
/// what an atlas mesh keeps so that a re-tessellation needs no new atlas.
struct TextureSet {
    std::vector<TextureSurface> textures;
    std::vector<int> orientation;  // winding of each patch's triangles
};

py::dict textureDict(const TextureSurface& t, int orientation) {
    py::dict d;
    d["order_u"] = t.orderU;
    d["order_v"] = t.orderV;
    d["knots_u"] = fromVector(t.knotsU);
    d["knots_v"] = fromVector(t.knotsV);
    d["points"] = points2(t.points, t.countV, t.countU);
    d["weights"] = fromVector(t.weights);
    d["orientation"] = orientation;
    return d;
}

TextureSet textureSetFrom(const py::list& dicts) {
    TextureSet set;
    int index = 0;
    for (const py::handle& h : dicts) {
        const py::dict d = py::reinterpret_borrow<py::dict>(h);
        const std::string where = "textures[" + std::to_string(index) + "]";
        TextureSurface t;
        t.orderU = d["order_u"].cast<int>();
        t.orderV = d["order_v"].cast<int>();
        t.knotsU = toVector(d["knots_u"].cast<DArray>(), where + ".knots_u");
        t.knotsV = toVector(d["knots_v"].cast<DArray>(), where + ".knots_v");
        const DArray pts = d["points"].cast<DArray>();
        if (pts.ndim() != 3 || pts.shape(2) != 2) shapeError(where + ".points", "(count_v, count_u, 2)", pts);
        t.countV = static_cast<int>(pts.shape(0));
        t.countU = static_cast<int>(pts.shape(1));
        for (py::ssize_t j = 0; j < pts.shape(0); ++j)
            for (py::ssize_t i = 0; i < pts.shape(1); ++i) t.points.emplace_back(pts.at(j, i, 0), pts.at(j, i, 1));
        if (d.contains("weights") && !d["weights"].is_none()) t.weights = toVector(d["weights"].cast<DArray>(), where + ".weights");
        t.validate();
        set.textures.push_back(std::move(t));
        set.orientation.push_back(d.contains("orientation") ? d["orientation"].cast<int>() : 1);
        ++index;
    }
    return set;
}

/// UVs of (patch, u, v) samples: n patch indices and an (n, 2) array of parameters.
DArray evaluateTextures(const std::vector<TextureSurface>& textures, const IArray& patch, const DArray& uv) {
    const py::ssize_t n = requireShape(uv, "uv", -1, 2);
    if (patch.ndim() != 1 || patch.shape(0) != n) shapeError("patch", "(" + std::to_string(n) + ",)", patch);
    DArray out = matrix(n, 2);
    const int32_t* pi = patch.data();
    const double* q = uv.data();
    for (py::ssize_t k = 0; k < n; ++k)
        if (pi[k] < 0 || pi[k] >= static_cast<int>(textures.size()))
            throw InvalidInput({Problem{-1, {}, "patch[" + std::to_string(k) + "]",
                                        "a patch index from 0 to " + std::to_string(textures.size() - 1),
                                        std::to_string(pi[k])}});
    double* o = out.mutable_data();
    {
        py::gil_scoped_release release;
        for (py::ssize_t k = 0; k < n; ++k) {
            const Eigen::Vector2d t = textures[pi[k]].evaluatePoint(q[2 * k], q[2 * k + 1]);
            o[2 * k] = t.x();
            o[2 * k + 1] = t.y();
        }
    }
    return out;
}

py::dict meshDict(const Tessellation& t, const std::vector<Eigen::Vector2d>& uvs) {
    const auto nv = static_cast<py::ssize_t>(t.positions.size());
    const auto nt = static_cast<py::ssize_t>(t.triangles.size());
    DArray pos = matrix(nv, 3), par = matrix(nv, 2), uv = matrix(nv, 2);
    IArray vp(nv), tri({nt, py::ssize_t(3)}), tp(nt);
    for (py::ssize_t i = 0; i < nv; ++i) {
        for (int c = 0; c < 3; ++c) pos.mutable_at(i, c) = t.positions[i][c];
        par.mutable_at(i, 0) = t.parameters[i].x();
        par.mutable_at(i, 1) = t.parameters[i].y();
        if (!uvs.empty()) {
            uv.mutable_at(i, 0) = uvs[i].x();
            uv.mutable_at(i, 1) = uvs[i].y();
        }
        vp.mutable_at(i) = t.vertexPatch[i];
    }
    for (py::ssize_t i = 0; i < nt; ++i) {
        for (int c = 0; c < 3; ++c) tri.mutable_at(i, c) = t.triangles[i][c];
        tp.mutable_at(i) = t.trianglePatch[i];
    }
    py::dict d;
    d["positions"] = pos;
    d["parameters"] = par;
    d["vertex_patch"] = vp;
    d["triangles"] = tri;
    d["triangle_patch"] = tp;
    if (!uvs.empty()) d["uvs"] = uv;
    return d;
}

/// The chart of each patch of a stored atlas, after checking there is one texture and
/// one chart per patch of the model.
/// A mesh dict (as meshDict writes, without "uvs") read back, every array's shape checked.
Tessellation tessellationFrom(const py::dict& d) {
    const DArray pos = d["positions"].cast<DArray>(), par = d["parameters"].cast<DArray>();
    const IArray vp = d["vertex_patch"].cast<IArray>(), tri = d["triangles"].cast<IArray>(),
                 tp = d["triangle_patch"].cast<IArray>();
    const py::ssize_t n = requireShape(pos, "positions", -1, 3);
    requireShape(par, "parameters", n, 2);
    if (vp.ndim() != 1 || vp.shape(0) != n) shapeError("vertex_patch", "(" + std::to_string(n) + ",)", vp);
    if (tri.ndim() != 2 || tri.shape(1) != 3) shapeError("triangles", "(m, 3)", tri);
    const py::ssize_t nt = tri.shape(0);
    if (tp.ndim() != 1 || tp.shape(0) != nt) shapeError("triangle_patch", "(" + std::to_string(nt) + ",)", tp);
    Tessellation t;
    for (py::ssize_t i = 0; i < n; ++i) {
        t.positions.emplace_back(pos.at(i, 0), pos.at(i, 1), pos.at(i, 2));
        t.parameters.emplace_back(par.at(i, 0), par.at(i, 1));
        t.vertexPatch.push_back(vp.at(i));
    }
    for (py::ssize_t k = 0; k < nt; ++k) {
        std::array<int, 3> f{tri.at(k, 0), tri.at(k, 1), tri.at(k, 2)};
        for (int v : f)
            if (v < 0 || v >= n)
                throw InvalidInput({Problem{-1, {}, "triangles[" + std::to_string(k) + "]",
                                            "vertex indices in [0, " + std::to_string(n) + ")", std::to_string(v)}});
        t.triangles.push_back(f);
        t.trianglePatch.push_back(tp.at(k));
    }
    return t;
}

std::vector<int> chartsPerPatch(const Model& model, const TextureSet& textures, const IArray& patchChart) {
    const std::size_t n = model.patches.size();
    if (textures.textures.size() != n)
        throw InvalidInput({Problem{-1, {}, "textures", "one per patch (" + std::to_string(n) + ")",
                                    std::to_string(textures.textures.size()) + " textures"}});
    if (patchChart.ndim() != 1 || static_cast<std::size_t>(patchChart.shape(0)) != n)
        shapeError("patch_chart", "(" + std::to_string(n) + ",)", patchChart);
    return std::vector<int>(patchChart.data(), patchChart.data() + n);
}

py::dict atlasSummary(const AtlasResult& a) {
    py::dict d;
    d["patches"] = a.patches.size();
    d["charts"] = a.charts.size();
    d["seams"] = a.seams.seams.size();
    d["packing_efficiency"] = a.packingEfficiency;
    d["tiles"] = a.tiles;
    py::list udim;
    for (const auto& c : a.charts) udim.append(1001 + c.tile);
    d["chart_udim"] = udim;
    d["metrics"] = metricsDict(a.overall);
    py::dict within;
    within["threshold"] = a.withinTolerance.threshold;
    within["area"] = a.withinTolerance.area;
    within["angle"] = a.withinTolerance.angle;
    py::list levels;
    for (const auto& l : a.withinTolerance.levels) {
        py::dict level;
        level["tolerance"] = l.tolerance;
        level["area"] = l.area;
        level["angle"] = l.angle;
        levels.append(level);
    }
    within["levels"] = levels;
    d["within_tolerance"] = within;
    const ChartStats& s = a.chartStats;
    d["segmentation_cuts"] = s.cuts;
    d["trials"] = s.trials;
    d["overlap_cuts"] = s.overlapCuts;
    d["orientation_cuts"] = s.orientationCuts;
    d["adjustment_cuts"] = s.adjustmentCuts;
    d["patches_beyond_tolerance"] = s.patchesBeyondTolerance;
    d["max_gap"] = s.maxGapAfter;
    d["overlaps_within_charts"] = s.overlapsWithinCharts;
    py::dict t;
    t["flatten"] = a.seconds.flatten;
    t["fit"] = a.seconds.fit;
    t["seams"] = a.seconds.seams;
    t["placement"] = a.seconds.placement;
    t["segmentation"] = a.seconds.segmentation;
    t["overlap"] = a.seconds.overlap;
    t["adjust"] = a.seconds.adjust;
    t["pack"] = a.seconds.pack;
    t["metrics"] = a.seconds.metrics;
    t["total"] = a.seconds.total;
    d["seconds"] = t;
    return d;
}

}  // namespace

/// The independent UV check's figures as a dict (Atlas.check() and uv_check()).
py::dict uvCheckDict(const UvCheck& c) {
    py::dict d;
    d["triangles"] = c.triangles;
    d["overlaps_within_charts"] = c.overlapsWithinCharts;
    d["overlaps_between_charts"] = c.overlapsBetweenCharts;
    d["flipped"] = c.flipped;
    d["zero_area"] = c.zeroArea;
    d["seam_pairs"] = c.seamPairs;
    d["max_seam_gap"] = c.maxSeamGap;
    return d;
}

#ifdef NURBS_ATLAS_HAS_SUBD
SubdMesh subdMeshFrom(const DArray& vertices, const IArray& faceSizes, const IArray& faceVertices,
                      const py::object& creaseEdges, const py::object& creaseSharpness) {
    requireShape(vertices, "vertices", -1, 3);
    if (faceSizes.ndim() != 1) shapeError("face_sizes", "(faces,)", faceSizes);
    if (faceVertices.ndim() != 1) shapeError("face_vertices", "(sum of face_sizes,)", faceVertices);
    SubdMesh m;
    for (py::ssize_t i = 0; i < vertices.shape(0); ++i)
        m.vertices.emplace_back(vertices.at(i, 0), vertices.at(i, 1), vertices.at(i, 2));
    m.faceSizes.assign(faceSizes.data(), faceSizes.data() + faceSizes.shape(0));
    m.faceVertices.assign(faceVertices.data(), faceVertices.data() + faceVertices.shape(0));
    if (!creaseEdges.is_none()) {
        const IArray e = creaseEdges.cast<IArray>();
        if (e.ndim() != 2 || e.shape(1) != 2) shapeError("crease_edges", "(k, 2)", e);
        const DArray w = creaseSharpness.cast<DArray>();
        if (w.ndim() != 1 || w.shape(0) != e.shape(0)) shapeError("crease_sharpness", "(k,) like crease_edges", w);
        for (py::ssize_t i = 0; i < e.shape(0); ++i) {
            m.creaseEdges.push_back({e.at(i, 0), e.at(i, 1)});
            m.creaseSharpness.push_back(w.at(i));
        }
    }
    return m;
}
#endif

PYBIND11_MODULE(_native, m) {
    m.doc() = "NURBS Atlas native core: NURBS evaluation, models, validation, tessellation.";
    m.attr("MAX_ORDER") = kMaxOrder;

    m.def("knot_vector", [](int count, int order, bool cyclic, bool endpoint, bool bezier) {
              return fromVector(blenderKnotVector(count, order, cyclic, endpoint, bezier));
          },
          py::arg("count"), py::arg("order"), py::arg("cyclic") = false, py::arg("endpoint") = false,
          py::arg("bezier") = false, "Blender 3.4.1's knot vector for one spline direction (calcknots).");
    m.def("blender_direction_problem", [](int count, int order, bool cyclic, bool endpoint, bool bezier) -> py::object {
              const std::string why = blenderDirectionProblem(count, order, cyclic, endpoint, bezier);
              return why.empty() ? py::object(py::none()) : py::object(py::str(why));
          },
          py::arg("count"), py::arg("order"), py::arg("cyclic") = false, py::arg("endpoint") = false,
          py::arg("bezier") = false, "None when Blender accepts the direction, else the reason.");
    m.def("tessellation_parameters",
          [](int count, int order, bool cyclic, bool endpoint, bool bezier, int resolution) {
              return fromVector(blenderTessellationParameters(count, order, cyclic, endpoint, bezier, resolution));
          },
          py::arg("count"), py::arg("order"), py::arg("cyclic"), py::arg("endpoint"), py::arg("bezier"),
          py::arg("resolution"), "The parameters at which Blender's to_mesh() samples one direction.");

    py::class_<NurbsSurface>(m, "Surface", "A rational tensor-product B-spline surface.")
        .def(py::init(&makeSurface), py::arg("order_u"), py::arg("order_v"), py::arg("knots_u"), py::arg("knots_v"),
             py::arg("points"), py::arg("weights") = py::none(),
             "points: (count_v, count_u, 3); weights: (count_v, count_u) or None. Raises ValueError when invalid.")
        .def_static(
            "from_blender",
            [](const DArray& points, int countU, int countV, int orderU, int orderV, bool cyclicU, bool cyclicV,
               bool endpointU, bool endpointV, bool bezierU, bool bezierV, const std::string& name) {
                BlenderSpline sp;
                sp.countU = countU;
                sp.countV = countV;
                sp.orderU = orderU;
                sp.orderV = orderV;
                sp.cyclicU = cyclicU;
                sp.cyclicV = cyclicV;
                sp.endpointU = endpointU;
                sp.endpointV = endpointV;
                sp.bezierU = bezierU;
                sp.bezierV = bezierV;
                const py::ssize_t n = requireShape(points, name + ".points", -1, 4);
                sp.points.resize(static_cast<std::size_t>(n));
                const double* d = points.data();
                for (py::ssize_t k = 0; k < n; ++k) sp.points[k] = Eigen::Vector4d(d[4 * k], d[4 * k + 1], d[4 * k + 2], d[4 * k + 3]);
                return surfaceFromBlender(sp, name);
            },
            py::arg("points"), py::arg("count_u"), py::arg("count_v"), py::arg("order_u"), py::arg("order_v"),
            py::arg("cyclic_u") = false, py::arg("cyclic_v") = false, py::arg("endpoint_u") = false,
            py::arg("endpoint_v") = false, py::arg("bezier_u") = false, py::arg("bezier_v") = false,
            py::arg("name") = "spline",
            "The open surface equal to a Blender spline: points (count_u*count_v, 4) of (x, y, z, w), u fastest.")
        .def_readonly("order_u", &NurbsSurface::orderU)
        .def_readonly("order_v", &NurbsSurface::orderV)
        .def_readonly("count_u", &NurbsSurface::countU)
        .def_readonly("count_v", &NurbsSurface::countV)
        .def_property_readonly("knots_u", [](const NurbsSurface& s) { return fromVector(s.knotsU); })
        .def_property_readonly("knots_v", [](const NurbsSurface& s) { return fromVector(s.knotsV); })
        .def_property_readonly("points", &surfacePoints)
        .def_property_readonly("weights", &surfaceWeights)
        .def_property_readonly("domain_u", [](const NurbsSurface& s) { return s.domainU(); })
        .def_property_readonly("domain_v", [](const NurbsSurface& s) { return s.domainV(); })
        .def("evaluate", &evaluateSurface, py::arg("uv"), py::arg("derivatives") = 0,
             "Points (and derivatives, normals) at uv (n, 2): a dict of (n, 3) arrays.")
        .def("__repr__", [](const NurbsSurface& s) {
            return "<Surface order " + std::to_string(s.orderU) + "x" + std::to_string(s.orderV) + ", " +
                   std::to_string(s.countU) + "x" + std::to_string(s.countV) + " points>";
        });

    py::class_<NurbsCurve2>(m, "Curve2", "A rational B-spline curve in a patch's parameter domain (a trim).")
        .def(py::init(&makeCurve), py::arg("order"), py::arg("knots"), py::arg("points"),
             py::arg("weights") = py::none())
        .def_readonly("order", &NurbsCurve2::order)
        .def_property_readonly("domain", [](const NurbsCurve2& c) { return c.domain(); })
        .def("evaluate", [](const NurbsCurve2& c, const DArray& t) {
            const std::vector<double> ts = toVector(t, "t");
            DArray out = matrix(static_cast<py::ssize_t>(ts.size()), 2);
            for (std::size_t i = 0; i < ts.size(); ++i) {
                const Eigen::Vector2d p = c.evaluatePoint(ts[i]);
                out.mutable_at(i, 0) = p.x();
                out.mutable_at(i, 1) = p.y();
            }
            return out;
        }, py::arg("t"));

    py::class_<Model>(m, "Model", "A list of trimmed NURBS patches.")
        .def(py::init<>())
        .def_readwrite("metres_per_unit", &Model::metresPerUnit)
        .def("add_patch",
             [](Model& model, const NurbsSurface& s, const std::string& name, int sourceId, const py::list& trims,
                bool reversed, bool freeEdges, const py::object& colour, int shapeFace) {
                 Patch p;
                 p.surface = s;
                 p.name = name;
                 p.sourceId = sourceId;
                 p.shapeFace = shapeFace;
                 p.reversed = reversed;
                 p.freeEdges = freeEdges;
                 if (!colour.is_none()) {
                     const auto c = colour.cast<std::vector<float>>();
                     if (c.size() != 3) throw py::value_error("colour: expected 3 components (r, g, b), found " + std::to_string(c.size()));
                     p.hasColour = true;
                     p.colour = Eigen::Vector3f(c[0], c[1], c[2]);
                 }
                 for (const auto& item : trims) {
                     auto pair = item.cast<py::tuple>();
                     TrimLoop loop;
                     loop.outer = pair[0].cast<bool>();
                     loop.curves = pair[1].cast<std::vector<NurbsCurve2>>();
                     p.trims.push_back(std::move(loop));
                 }
                 model.patches.push_back(std::move(p));
                 return static_cast<int>(model.patches.size()) - 1;
             },
             py::arg("surface"), py::arg("name") = "", py::arg("source_id") = -1, py::arg("trims") = py::list(),
             py::arg("reversed") = false, py::arg("free_edges") = false, py::arg("colour") = py::none(),
             py::arg("shape_face") = -1,
             "Appends a patch; trims is a list of (outer: bool, [Curve2, ...]); colour (r, g, b) linear; shape_face: "
             "the 1-based face of the stored B-rep shape it was read from when not face source_id (a piece of a "
             "split closed face), -1 otherwise. Returns its index.")
        .def_readonly("topology_known", &Model::topologyKnown)
        .def_property_readonly("adjacency", [](const Model& model) { return model.adjacency; },
                               "Pairs (a <= b) of patches that share an edge, when the topology is known.")
        .def("set_adjacency",
             [](Model& model, const py::list& pairs) {
                 model.adjacency.clear();
                 model.adjacencyTolerance.clear();
                 model.topologyKnown = true;
                 for (const auto& item : pairs) {
                     const auto v = item.cast<std::vector<double>>();
                     if (v.size() != 2 && v.size() != 3)
                         throw py::value_error("adjacency: expected (a, b) or (a, b, tolerance), found " +
                                               std::to_string(v.size()) + " numbers");
                     model.addAdjacency(static_cast<int>(v[0]), static_cast<int>(v[1]), v.size() == 3 ? v[2] : 0.0);
                 }
             },
             py::arg("pairs"),
             "Makes the topology known: only these pairs (a, b[, tolerance]) and patches with free edges are sewn.")
        .def("patch_colour", [](const Model& model, int i) -> py::object {
            if (i < 0 || i >= static_cast<int>(model.patches.size())) throw py::index_error("patch index out of range");
            const Patch& p = model.patches[i];
            if (!p.hasColour) return py::none();
            return py::make_tuple(p.colour[0], p.colour[1], p.colour[2]);
        })
        .def_property_readonly("patch_count", [](const Model& model) { return model.patches.size(); })
        .def("surface", [](const Model& model, int i) {
            if (i < 0 || i >= static_cast<int>(model.patches.size())) throw py::index_error("patch index out of range");
            return model.patches[i].surface;
        })
        .def("is_trimmed", [](const Model& model, int i) {
                 if (i < 0 || i >= static_cast<int>(model.patches.size())) throw py::index_error("patch index out of range");
                 return model.patches[i].isTrimmed();
             },
             py::arg("index"), "Whether patch `index` has trim loops.")
        .def("patch_name", [](const Model& model, int i) {
            if (i < 0 || i >= static_cast<int>(model.patches.size())) throw py::index_error("patch index out of range");
            return model.patches[i].name;
        })
        .def("validate", [](const Model& model) { return problemList(validate(model)); },
             "Every problem as a dict (patch, patch_name, field, expected, found, message).")
        .def("validate_or_raise", [](const Model& model) { validateOrThrow(model); },
             "Raises ValueError listing every problem.")
        .def("to_json", &modelToJson);

#ifdef NURBS_ATLAS_HAS_CAD
    py::class_<CadImport>(m, "CadImport", "A CAD file read through Open CASCADE: a model of trimmed NURBS patches.")
        .def_readonly("model", &CadImport::model)
        .def_readonly("faces", &CadImport::faces)
        .def_readonly("trimmed_faces", &CadImport::trimmedFaces)
        .def_readonly("split_faces", &CadImport::splitFaces)
        .def_readonly("split_notes", &CadImport::splitNotes)
        .def_readonly("format", &CadImport::format)
        .def_property_readonly("skipped", [](const CadImport& c) {
            py::list out;
            for (const auto& s : c.skipped) out.append(py::make_tuple(s.face, s.reason));
            return out;
        })
        .def("tessellate", [](const CadImport& c, double relativeDeflection) {
                 Tessellation t;
                 {
                     py::gil_scoped_release release;
                     t = tessellateCad(c, relativeDeflection);
                 }
                 return meshDict(t, {});
             },
             py::arg("relative_deflection") = 1e-3,
             "Open CASCADE's trimmed, watertight mesh with the (u,v) of each node (dict as tessellate()).")
        .def("brep", [](const CadImport& c) { return py::bytes(cadShapeBrep(c)); },
             "The converted faces as BRep text (bytes), to keep the shape and mesh it again (tessellate_brep).");
    m.def("tessellate_brep",
          [](const py::bytes& brep, const Model& model, double relativeDeflection) {
              const std::string text = brep;
              Tessellation t;
              {
                  py::gil_scoped_release release;
                  t = tessellateBrep(text, model, relativeDeflection);
              }
              return meshDict(t, {});
          },
          py::arg("brep"), py::arg("model"), py::arg("relative_deflection") = 1e-3,
          "Open CASCADE's mesh of a shape kept as CadImport.brep(), positions from `model` (scaled as it is).");
    m.def("read_cad", [](const std::string& path) {
              CadImport c;
              {
                  py::gil_scoped_release release;
                  c = readCad(path);
              }
              return c;
          },
          py::arg("path"), "Reads .step/.stp/.iges/.igs/.brep (ValueError naming the file when unreadable).");
    m.def("write_cad_demo_part", &writeCadDemoPart, py::arg("path"),
          "Writes the embedded CAD test part (a filleted, drilled block built with Open CASCADE) as .brep, .step or .iges.");
    m.def("write_cad_revolved_part", &writeCadRevolvedPart, py::arg("path"),
          "Writes the second embedded part (a turned knob with a slot and cross holes) by the path's extension.");
    m.def("write_cad_closed_faces", &writeCadClosedFaces, py::arg("path"),
          "Writes the embedded closed-face model (sphere, torus, cone, cut cylinder, 0.1 um box) by the path's extension.");
#endif
    m.def("split_closed_patches",
          [](const Model& model, int pieces) {
              std::vector<int> origin;
              Model out = splitClosedPatches(model, pieces, &origin);
              return py::make_tuple(out, origin);
          },
          py::arg("model"), py::arg("pieces") = 4,
          "(model, origin): every untrimmed patch that closes on itself cut exactly, at the same (u,v), so that "
          "no piece turns more than 1/`pieces` of a full turn in either direction; origin[i] is the original "
          "index of piece i.");
    m.def("read_bpt", &readBpt, py::arg("path"), "Reads a .bpt Bezier patch file (ValueError naming the line when bad).");
    m.def("flatten", [](const Model& model, int gridCells, const std::string& solver, int diagonals, bool preventFoldovers,
                        int threads) {
              const FlattenOptions opt = flattenOptionsFrom(gridCells, solver, diagonals, preventFoldovers);
              ModelTexture result;
              {
                  py::gil_scoped_release release;
                  RunContext ctx(threads);
                  result = textureModel(model, opt, {}, &ctx);
              }
              py::list out;
              for (const PatchTexture& p : result.patches) {
                  const FlattenResult& f = p.flat;
                  const TextureSurface& t = p.fit.texture;
                  py::dict d;
                  d["energy"] = f.energy;
                  d["start_energy"] = f.startEnergy;
                  d["iterations"] = f.iterations;
                  d["converged"] = f.converged;
                  d["grid_foldovers"] = f.foldovers;
                  d["dropped_springs"] = f.droppedSprings;
                  d["grid_uv"] = points2(f.params, f.cellsV + 1, f.cellsU + 1);
                  d["grid_flat"] = points2(f.flat, f.cellsV + 1, f.cellsU + 1);
                  d["texture_knots_u"] = fromVector(t.knotsU);
                  d["texture_knots_v"] = fromVector(t.knotsV);
                  d["texture_order_u"] = t.orderU;
                  d["texture_order_v"] = t.orderV;
                  d["texture_points"] = points2(t.points, t.countV, t.countU);
                  d["texture_weights"] = fromVector(t.weights);
                  d["fit_max_error"] = p.fit.maxError;
                  d["fit_rms_error"] = p.fit.rmsError;
                  d["metrics"] = metricsDict(p.metrics);
                  out.append(d);
              }
              return out;
          },
          py::arg("model"), py::arg("grid_cells") = 16, py::arg("solver") = "newton", py::arg("diagonals") = 2,
          py::arg("prevent_foldovers") = true, py::arg("threads") = 0,
          "Flattens every patch (in parallel, GIL released), fits its texture NURBS and measures it: one dict per patch.");
    m.def("mesh_distortion", [](const DArray& positions, const DArray& uvs, const IArray& triangles) {
              const py::ssize_t n = requireShape(positions, "positions", -1, 3);
              requireShape(uvs, "uvs", n, 2);
              if (triangles.ndim() != 2 || triangles.shape(1) != 3) shapeError("triangles", "(m, 3)", triangles);
              std::vector<Eigen::Vector3d> p(n);
              std::vector<Eigen::Vector2d> q(n);
              for (py::ssize_t i = 0; i < n; ++i) {
                  p[i] = Eigen::Vector3d(positions.at(i, 0), positions.at(i, 1), positions.at(i, 2));
                  q[i] = Eigen::Vector2d(uvs.at(i, 0), uvs.at(i, 1));
              }
              std::vector<std::array<int, 3>> tri(triangles.shape(0));
              for (py::ssize_t k = 0; k < triangles.shape(0); ++k)
                  for (int c = 0; c < 3; ++c) {
                      const int v = triangles.at(k, c);
                      if (v < 0 || v >= n)
                          throw InvalidInput({Problem{-1, {}, "triangles[" + std::to_string(k) + "]",
                                                      "vertex indices from 0 to " + std::to_string(n - 1), std::to_string(v)}});
                      tri[k][c] = v;
                  }
              DistortionAccumulator acc;
              accumulateMesh(p, q, tri, acc);
              return metricsDict(acc.finish());
          },
          py::arg("positions"), py::arg("uvs"), py::arg("triangles"),
          "Stretch, area and angle distortion of any triangle mesh with UVs (the same definition as the continuous metrics).");

    py::class_<RunContext>(m, "RunContext",
                           "Progress and cancellation of a long call: pass it in, poll progress, call cancel() from "
                           "another thread; the call then raises nurbs_atlas._native.Cancelled.")
        .def(py::init<int>(), py::arg("threads") = 0)
        .def("cancel", &RunContext::cancel)
        .def_property_readonly("cancelled", &RunContext::cancelled)
        .def_property_readonly("progress", &RunContext::progress)
        .def_property_readonly("stage", [](const RunContext& c) { return std::string(c.stage()); },
                               "The stage the call is in: 'seams', 'flattening', 'fitting', 'charts', 'packing', "
                               "'measuring', or '' before it starts");
    py::register_exception<Cancelled>(m, "Cancelled");

    py::class_<TextureSet>(m, "TextureSet", "The texture NURBS of an atlas, one per patch, evaluable at any (u,v).")
        .def(py::init(&textureSetFrom), py::arg("textures"))
        .def("__len__", [](const TextureSet& t) { return t.textures.size(); })
        .def("evaluate", [](const TextureSet& t, const IArray& patch, const DArray& uv) {
                 return evaluateTextures(t.textures, patch, uv);
             },
             py::arg("patch"), py::arg("uv"), "Atlas UVs (n, 2) of n (patch, (u,v)) samples.")
        .def("refine", [](const TextureSet& t, const py::dict& mesh, const Model& model, double tolerance,
                          const std::vector<int>& patches) {
                 Tessellation m = tessellationFrom(mesh);
                 {
                     py::gil_scoped_release release;
                     TextureRefineOptions o;
                     o.tolerance = tolerance;
                     o.patches = patches;
                     refineForTexture(m, model, t.textures, o);
                 }
                 return meshDict(m, {});
             },
             py::arg("mesh"), py::arg("model"), py::arg("tolerance") = TextureRefineOptions{}.tolerance,
             py::arg("patches") = std::vector<int>{},
             "The mesh (a tessellate() dict of `model`) with edges flipped or split where a triangle's map into "
             "these textures differs from theirs by more than `tolerance` in a singular value (refineForTexture), "
             "in the given patches (all when empty); new vertices appended.")
        .def("orientation", [](const TextureSet& t) {
            IArray o(static_cast<py::ssize_t>(t.orientation.size()));
            std::copy(t.orientation.begin(), t.orientation.end(), o.mutable_data());
            return o;
        })
        .def("to_list", [](const TextureSet& t) {
            py::list out;
            for (std::size_t i = 0; i < t.textures.size(); ++i) out.append(textureDict(t.textures[i], t.orientation[i]));
            return out;
        });

    py::class_<AtlasResult>(m, "Atlas", "A texture atlas of a model: charts of whole patches, a texture NURBS per patch.")
        .def_property_readonly("summary", &atlasSummary)
        .def_property_readonly("charts", [](const AtlasResult& a) {
            py::list out;
            for (const auto& c : a.charts) out.append(py::cast(c.patches));
            return out;
        })
        .def_property_readonly("patch_chart", [](const AtlasResult& a) {
            IArray o(static_cast<py::ssize_t>(a.patches.size()));
            for (std::size_t i = 0; i < a.patches.size(); ++i) o.mutable_at(i) = a.patches[i].chart;
            return o;
        })
        .def_property_readonly("seams", [](const AtlasResult& a) {
            py::list out;
            for (std::size_t k = 0; k < a.seams.seams.size(); ++k) {
                py::dict d;
                d["a"] = a.seams.seams[k].a;
                d["b"] = a.seams.seams[k].b;
                d["state"] = seamStateName(a.seamStates[k]);
                d["sew_order"] = a.sewOrder[k];
                d["length"] = a.seams.seams[k].length;
                d["normal_dot"] = a.seams.seams[k].normalDot;
                out.append(d);
            }
            return out;
        })
        .def("patch_metrics", [](const AtlasResult& a, int i) {
            if (i < 0 || i >= static_cast<int>(a.patches.size())) throw py::index_error("patch index out of range");
            return metricsDict(a.patches[i].metrics);
        })
        .def("texture_set", [](const AtlasResult& a) {
            TextureSet t;
            for (const auto& p : a.patches) {
                t.textures.push_back(p.texture);
                t.orientation.push_back(p.orientation);
            }
            return t;
        })
        .def("mesh", [](const AtlasResult& a, const Model& model, int samplesPerSpan) {
                 if (model.patches.size() != a.patches.size())
                     throw InvalidInput({Problem{-1, {}, "model", "the model of the atlas (" + std::to_string(a.patches.size()) +
                                                 " patches)", std::to_string(model.patches.size()) + " patches"}});
                 AtlasMesh mesh;
                 {
                     py::gil_scoped_release release;
                     mesh = atlasMesh(model, a, samplesPerSpan);
                 }
                 return meshDict(mesh.mesh, mesh.uvs);
             },
             py::arg("model"), py::arg("samples_per_span") = 8,
             "The model tessellated with samples_per_span per knot span, UVs from the texture NURBS, triangles "
             "wound so that every UV triangle is counter-clockwise.")
        .def("check", [](const AtlasResult& a, const Model& model, int samplesPerSpan) {
                 UvCheck c;
                 {
                     py::gil_scoped_release release;
                     c = checkAtlasMesh(a, atlasMesh(model, a, samplesPerSpan));
                 }
                 return uvCheckDict(c);
             },
             py::arg("model"), py::arg("samples_per_span") = 8, "The independent UV check on a tessellation.")
        .def("to_json", [](const AtlasResult& a, const Model& model) { return atlasJson(model, a); })
        .def_property_readonly("atlas_scale", [](const AtlasResult& a) { return a.atlasScale; })
        .def_property_readonly("seam_states", [](const AtlasResult& a) {
            py::list out;
            for (SeamState st : a.seamStates) out.append(static_cast<int>(st));
            return out;
        })
        .def("pattern_svg", [](const AtlasResult& a, const Model& model) { return sewingPatternSvg(model, a); },
             py::arg("model"), "The sewing pattern at true size (mm) as SVG text.")
        .def_property_readonly("tiles", [](const AtlasResult& a) { return a.tiles; })
        .def("layout_png",
             [](const AtlasResult& a, int size, int udim) {
                 if (udim < 1001 || udim > 1000 + a.tiles)
                     throw InvalidInput({Problem{-1, {}, "udim", "a tile of the atlas, 1001 to " + std::to_string(1000 + a.tiles),
                                                 std::to_string(udim)}});
                 return py::bytes(layoutPng(a, size, udim - 1001));
             },
             py::arg("size") = 1024, py::arg("udim") = 1001, "The atlas layout (of one UDIM tile) as PNG bytes.");

    m.def("layout_png",
          [](const Model& model, const TextureSet& textures, const IArray& patchChart, int size) {
              const std::vector<int> chart = chartsPerPatch(model, textures, patchChart);
              std::string png;
              {
                  py::gil_scoped_release release;
                  const SeamGraph g = buildSeams(model);
                  png = layoutPng(g.boundaries, textures.textures, chart, size);
              }
              return py::bytes(png);
          },
          py::arg("model"), py::arg("textures"), py::arg("patch_chart"), py::arg("size") = 1024,
          "The layout of a stored atlas as PNG bytes.");
    py::class_<Pattern>(m, "Pattern", "A sewing pattern: every chart as a piece at true size (mm), maybe nested on a roll.")
        .def_property_readonly("pieces", [](const Pattern& p) { return p.pieces.size(); })
        .def_property_readonly("nested", [](const Pattern& p) { return p.nested; })
        .def_property_readonly("width", [](const Pattern& p) { return p.width; }, "mm: the roll's width, or the atlas' side")
        .def_property_readonly("length", [](const Pattern& p) { return p.length; }, "mm: the roll's length used")
        .def_property_readonly("yield_", [](const Pattern& p) { return p.yield; }, "piece area (cut lines) / layout area")
        .def_property_readonly("cut_seams", [](const Pattern& p) { return p.cutSeams; })
        .def("svg", [](const Pattern& p) { return patternSvg(p); }, "SVG text at true size (mm).")
        .def("write_dxf", [](const Pattern& p, const std::string& path) {
                 py::gil_scoped_release release;
                 writePatternDxf(p, path);
             }, py::arg("path"), "Writes the pattern as DXF (mm) to path.")
        .def("png", [](const Pattern& p, int pixels) { return py::bytes(patternPng(p, pixels)); },
             py::arg("pixels") = 1024, "The layout as PNG bytes, pixels across.")
        .def("to_json", [](const Pattern& p) { return patternJson(p); });

    m.def("sewing_pattern",
          [](const Model& model, const TextureSet& textures, const IArray& patchChart, const std::vector<int>& seamStates,
             double atlasScale, const std::string& strictness, const std::array<double, 3>& direction,
             double rollWidth, double gap, double seamAllowance) {
              const std::vector<int> chart = chartsPerPatch(model, textures, patchChart);
              std::vector<Problem> problems;
              auto check = [&](const char* field, double v, const char* expected) {
                  if (!(std::isfinite(v) && v >= 0.0 && v <= 1e6))
                      problems.push_back(Problem{-1, {}, field, expected, std::to_string(v)});
              };
              check("roll_width", rollWidth, "0 (no nesting) or a width in mm up to 1e6");
              check("gap", gap, "a gap in mm from 0 to 1e6");
              check("seam_allowance", seamAllowance, "an allowance in mm from 0 to 1e6");
              if (!problems.empty()) throw InvalidInput(std::move(problems));
              PatternOptions o;
              o.strictness = parseStrictness(strictness);
              o.direction = Eigen::Vector3d(direction[0], direction[1], direction[2]);
              o.rollWidthMm = rollWidth;
              o.gapMm = gap;
              o.seamAllowanceMm = seamAllowance;
              py::gil_scoped_release release;
              const SeamGraph g = buildSeams(model);
              if (g.seams.size() != seamStates.size())
                  throw InvalidInput({Problem{-1, {}, "seam_states", std::to_string(g.seams.size()) +
                                              " states (the model's seams)", std::to_string(seamStates.size())}});
              std::vector<SeamState> states;
              for (int v : seamStates) states.push_back(static_cast<SeamState>(std::clamp(v, 0, 5)));
              return buildPattern(model, g, states, textures.textures, chart, atlasScale, o);
          },
          py::arg("model"), py::arg("textures"), py::arg("patch_chart"), py::arg("seam_states"), py::arg("atlas_scale"),
          py::kw_only(), py::arg("strictness") = "NONE", py::arg("direction") = std::array<double, 3>{0, 0, 1},
          py::arg("roll_width") = 0.0, py::arg("gap") = 5.0, py::arg("seam_allowance") = 0.0,
          "The sewing pattern of a stored atlas (its seams are rebuilt from the model, deterministically): pieces at "
          "true size, nested on a roll roll_width mm wide when > 0, turned as the strictness allows, a seam allowance "
          "in mm.");

    m.def("uv_check",
          [](const DArray& positions, const DArray& uvs, const IArray& triangles, const IArray& trianglePatch,
             const IArray& patchChart, const py::object& measurePairs) {
              const py::ssize_t n = requireShape(positions, "positions", -1, 3);
              requireShape(uvs, "uvs", n, 2);
              if (triangles.ndim() != 2 || triangles.shape(1) != 3) shapeError("triangles", "(m, 3)", triangles);
              const py::ssize_t nt = triangles.shape(0);
              if (trianglePatch.ndim() != 1 || trianglePatch.shape(0) != nt)
                  shapeError("triangle_patch", "(" + std::to_string(nt) + ",)", trianglePatch);
              std::vector<Eigen::Vector3d> p(n);
              std::vector<Eigen::Vector2d> q(n);
              for (py::ssize_t i = 0; i < n; ++i) {
                  p[i] = Eigen::Vector3d(positions.at(i, 0), positions.at(i, 1), positions.at(i, 2));
                  q[i] = Eigen::Vector2d(uvs.at(i, 0), uvs.at(i, 1));
              }
              std::vector<std::array<int, 3>> tri(nt);
              std::vector<int> tp(nt);
              const int patches = static_cast<int>(patchChart.ndim() == 1 ? patchChart.shape(0) : 0);
              for (py::ssize_t k = 0; k < nt; ++k) {
                  for (int c = 0; c < 3; ++c) {
                      const int v = triangles.at(k, c);
                      if (v < 0 || v >= n)
                          throw InvalidInput({Problem{-1, {}, "triangles[" + std::to_string(k) + "]",
                                                      "vertex indices from 0 to " + std::to_string(n - 1), std::to_string(v)}});
                      tri[k][c] = v;
                  }
                  tp[k] = trianglePatch.at(k);
                  if (tp[k] < 0 || tp[k] >= patches)
                      throw InvalidInput({Problem{-1, {}, "triangle_patch[" + std::to_string(k) + "]",
                                                  "a patch index from 0 to " + std::to_string(patches - 1),
                                                  std::to_string(tp[k])}});
              }
              std::vector<int> chart(patchChart.data(), patchChart.data() + patches), sign(patches, 1);
              UvCheckOptions o;
              std::vector<std::pair<int, int>> pairs;
              if (!measurePairs.is_none()) {
                  const IArray mp = measurePairs.cast<IArray>();
                  if (mp.ndim() != 2 || mp.shape(1) != 2) shapeError("measure_pairs", "(k, 2)", mp);
                  for (py::ssize_t k = 0; k < mp.shape(0); ++k)
                      pairs.emplace_back(std::min(mp.at(k, 0), mp.at(k, 1)), std::max(mp.at(k, 0), mp.at(k, 1)));
                  std::sort(pairs.begin(), pairs.end());
                  o.measurePair = [&pairs](int a, int b) {
                      return std::binary_search(pairs.begin(), pairs.end(), std::make_pair(a, b));
                  };
              }
              UvCheck c;
              {
                  py::gil_scoped_release release;
                  c = checkUvLayout(p, q, tri, tp, chart, sign, o);
              }
              return uvCheckDict(c);
          },
          py::arg("positions"), py::arg("uvs"), py::arg("triangles"), py::arg("triangle_patch"), py::arg("patch_chart"),
          py::arg("measure_pairs") = py::none(),
          "The independent UV check of any triangle mesh: overlapping triangle pairs within and between charts, flipped "
          "triangles (counter-clockwise expected), UV gaps where two patches of one chart meet in 3D along an edge "
          "(only between the patch pairs of measure_pairs (k, 2) when given: the sewn ones).");
    m.def("build_atlas",
          [](const Model& model, const std::string& strictness, const std::array<double, 3>& direction, double threshold,
             int gridCells, int textureSize, int margin, int threads, RunContext* context, const std::string& solver,
             int diagonals, const std::string& pack, int tiles) {
              AtlasOptions o;
              // The paper solver as published (no fold prevention): solver='paper' is the
              // published algorithm's choice.
              // Ranges are checked once, by buildAtlas (options.h).
              o.flatten = flattenOptionsFrom(gridCells, solver, diagonals, parseSolver(solver) != FlattenSolver::Paper);
              o.pack.method = parsePackMethod(pack);
              o.charts.strictness = parseStrictness(strictness);
              o.charts.direction = Eigen::Vector3d(direction[0], direction[1], direction[2]);
              o.charts.threshold = threshold;
              o.pack.textureSize = textureSize;
              o.pack.marginPixels = margin;
              o.pack.tiles = tiles;
              AtlasResult a;
              {
                  py::gil_scoped_release release;
                  RunContext own(threads);
                  a = buildAtlas(model, o, context ? context : &own);
              }
              return a;
          },
          py::arg("model"), py::arg("strictness") = "NONE", py::arg("direction") = std::array<double, 3>{0, 0, 1},
          py::arg("threshold") = 0.1, py::arg("grid_cells") = 16, py::arg("texture_size") = 2048, py::arg("margin") = 4,
          py::arg("threads") = 0, py::arg("context") = nullptr, py::arg("solver") = "newton", py::arg("diagonals") = 2,
          py::arg("pack") = "horizon", py::arg("tiles") = 1,
          "The whole pipeline (flatten, fit, seams, charts, pack), GIL released; ValueError for bad input naming the "
          "patch and field, Cancelled when the context was cancelled. solver='paper' (the paper solver as published, "
          "without fold prevention), diagonals=1 and pack='boxes' give the published algorithm's choices. tiles > 1 "
          "spreads the charts over that many UDIM tiles (1001, 1002, ... in rows of ten) at one texel density, "
          "texture_size being one tile's.");
    m.def("atlas_option_ranges",
          [] {
              py::dict d;
              for (const OptionRange& r : atlasOptionRanges()) {
                  py::dict e;
                  e["min"] = r.whole ? py::object(py::int_(static_cast<long>(r.lo))) : py::object(py::float_(r.lo));
                  e["max"] = r.whole ? py::object(py::int_(static_cast<long>(r.hi))) : py::object(py::float_(r.hi));
                  e["meaning"] = r.meaning;
                  d[r.name] = e;
              }
              return d;
          },
          "The numeric atlas options and the values build_atlas takes: name -> {min, max, meaning}.");
    m.def("wavy_sheet", &wavySheet, py::arg("patches"),
          "A generated model of exactly `patches` bicubic patches (a wavy sheet, every seventh with a hole): the "
          "benchmark's scaling model, also the CLI's sheet:N.");
    m.def("demo_model", &demoModel, "The embedded demo model: a vase, a trimmed plate and a filleted, drilled box (20 patches).");
    m.def("filleted_box", &filletedBox, py::arg("width") = 2.0, py::arg("depth") = 1.4, py::arg("height") = 0.8,
          py::arg("radius") = 0.25, py::arg("hole_radius") = 0.25, "A CAD-like test solid of 14 NURBS patches.");
#ifdef NURBS_ATLAS_HAS_SUBD
    m.def("subdivision_model",
          [](const DArray& vertices, const IArray& faceSizes, const IArray& faceVertices, const py::object& creaseEdges,
             const py::object& creaseSharpness, int isolation, bool sharpCorners) {
              const SubdMesh mesh = subdMeshFrom(vertices, faceSizes, faceVertices, creaseEdges, creaseSharpness);
              SubdOptions o;
              o.isolationLevel = isolation;
              o.sharpBoundaryCorners = sharpCorners;
              SubdModel sm;
              {
                  py::gil_scoped_release release;
                  sm = subdivisionModel(mesh, o);
              }
              py::dict info;
              info["base_face"] = sm.baseFace;
              info["corner"] = sm.corner;
              info["max_fit_error"] = sm.maxFitError;
              info["irregular_faces"] = sm.irregularFaces;
              return py::make_tuple(sm.model, info);
          },
          py::arg("vertices"), py::arg("face_sizes"), py::arg("face_vertices"), py::arg("crease_edges") = py::none(),
          py::arg("crease_sharpness") = py::none(), py::arg("isolation") = 2, py::arg("sharp_corners") = false,
          "The Catmull-Clark limit surface of a polygon mesh through OpenSubdiv: (Model, info) with one bicubic NURBS "
          "patch per ptex face (a quad, or each corner of another polygon). Sharpness as OpenSubdiv's (Blender's "
          "crease c is 10 c^2). ValueError naming the face or field when the mesh is broken.");
    m.def("faceted_model",
          [](const DArray& vertices, const IArray& faceSizes, const IArray& faceVertices) {
              const SubdMesh mesh = subdMeshFrom(vertices, faceSizes, faceVertices, py::none(), py::none());
              SubdModel sm;
              {
                  py::gil_scoped_release release;
                  sm = facetedModel(mesh);
              }
              py::dict info;
              info["base_face"] = sm.baseFace;
              info["corner"] = sm.corner;
              info["max_fit_error"] = 0.0;
              info["irregular_faces"] = 0;
              return py::make_tuple(sm.model, info);
          },
          py::arg("vertices"), py::arg("face_sizes"), py::arg("face_vertices"),
          "A polygon mesh as it is: (Model, info) with a bilinear patch per quad and per corner of another polygon, "
          "laid out as subdivision_model's. ValueError naming the face or field when the mesh is broken.");
    m.def("subdivision_limit",
          [](const DArray& vertices, const IArray& faceSizes, const IArray& faceVertices, const IArray& ptexFace,
             const DArray& uv, const py::object& creaseEdges, const py::object& creaseSharpness, int isolation,
             bool sharpCorners) {
              const SubdMesh mesh = subdMeshFrom(vertices, faceSizes, faceVertices, creaseEdges, creaseSharpness);
              requireShape(uv, "uv", -1, 2);
              const py::ssize_t n = uv.shape(0);
              if (ptexFace.ndim() != 1 || ptexFace.shape(0) != n) shapeError("ptex_face", "(n,) like uv", ptexFace);
              std::vector<int> faces(ptexFace.data(), ptexFace.data() + n);
              std::vector<Eigen::Vector2d> params(n);
              for (py::ssize_t i = 0; i < n; ++i) params[i] = Eigen::Vector2d(uv.at(i, 0), uv.at(i, 1));
              SubdOptions o;
              o.isolationLevel = isolation;
              o.sharpBoundaryCorners = sharpCorners;
              const auto pts = subdivisionLimit(mesh, faces, params, o);
              DArray out = matrix(n, 3);
              for (py::ssize_t i = 0; i < n; ++i)
                  for (int k = 0; k < 3; ++k) out.mutable_at(i, k) = pts[i][k];
              return out;
          },
          py::arg("vertices"), py::arg("face_sizes"), py::arg("face_vertices"), py::arg("ptex_face"), py::arg("uv"),
          py::arg("crease_edges") = py::none(), py::arg("crease_sharpness") = py::none(), py::arg("isolation") = 2,
          py::arg("sharp_corners") = false,
          "OpenSubdiv's own limit points at (u,v) of ptex faces (the reference the NURBS patches are fitted to).");
#endif
    m.def("tessellate_uniform", [](const Model& model, const py::object& segments) {
              std::vector<int> per;
              if (py::isinstance<py::int_>(segments)) {
                  per.assign(model.patches.size(), segments.cast<int>());
              } else {
                  const IArray a = segments.cast<IArray>();
                  if (a.ndim() != 1) shapeError("segments", "an int or (patches,)", a);
                  per.assign(a.data(), a.data() + a.shape(0));
              }
              Tessellation t;
              {
                  py::gil_scoped_release release;
                  t = tessellateUniform(model, per);
              }
              return meshDict(t, {});
          },
          py::arg("model"), py::arg("segments"),
          "segments x segments equal steps over each patch's domain (an int, or one per patch; a subdivision surface "
          "at level L: 2^L per quad, 2^(L-1) per corner patch of another polygon); dict as tessellate().");
    m.def("tessellate", [](const Model& model, int samplesPerSpan) {
              Tessellation t;
              {
                  py::gil_scoped_release release;
                  t = tessellateGrid(model, samplesPerSpan);
              }
              return meshDict(t, {});
          },
          py::arg("model"), py::arg("samples_per_span") = 8,
          "A grid tessellation with (u,v) per vertex: dict of positions, parameters, vertex_patch, triangles, triangle_patch.");
}
