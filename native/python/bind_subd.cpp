// The binding of subdivision surfaces (OpenSubdiv), built only with it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/subd.h"

#include "binding.h"

namespace nurbs_atlas::binding {
namespace {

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

}  // namespace

void bindSubd(py::module_& m) {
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
}

}  // namespace nurbs_atlas::binding
