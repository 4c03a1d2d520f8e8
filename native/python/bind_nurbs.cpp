// The binding of NURBS surfaces and trim curves, and of Blender's knot rule.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/io_blender.h"
#include "nurbs_atlas/nurbs.h"
#include "nurbs_atlas/tessellate.h"

#include "binding.h"

namespace nurbs_atlas::binding {
namespace {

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

}  // namespace

void bindNurbs(py::module_& m) {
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

}

}  // namespace nurbs_atlas::binding
