#include "numpy_interop.h"

#include <sstream>

namespace nurbs_atlas::binding {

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

UvMesh uvMeshFrom(const DArray& positions, const DArray& uvs, const IArray& triangles) {
    const py::ssize_t n = requireShape(positions, "positions", -1, 3);
    requireShape(uvs, "uvs", n, 2);
    if (triangles.ndim() != 2 || triangles.shape(1) != 3) shapeError("triangles", "(m, 3)", triangles);
    UvMesh m;
    m.positions.resize(n);
    m.uvs.resize(n);
    for (py::ssize_t i = 0; i < n; ++i) {
        m.positions[i] = Eigen::Vector3d(positions.at(i, 0), positions.at(i, 1), positions.at(i, 2));
        m.uvs[i] = Eigen::Vector2d(uvs.at(i, 0), uvs.at(i, 1));
    }
    m.triangles.resize(triangles.shape(0));
    for (py::ssize_t k = 0; k < triangles.shape(0); ++k)
        for (int c = 0; c < 3; ++c) {
            const int v = triangles.at(k, c);
            if (v < 0 || v >= n)
                throw InvalidInput({Problem{-1, {}, "triangles[" + std::to_string(k) + "]",
                                            "vertex indices from 0 to " + std::to_string(n - 1), std::to_string(v)}});
            m.triangles[k][c] = v;
        }
    return m;
}

}  // namespace nurbs_atlas::binding
