// The binding of models: patches, validation, the embedded models, readers and tessellations.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/model.h"
#include "nurbs_atlas/model_io.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

#include "binding.h"

namespace nurbs_atlas::binding {

void bindModel(py::module_& m) {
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
    m.def("wavy_sheet", &wavySheet, py::arg("patches"),
          "A generated model of exactly `patches` bicubic patches (a wavy sheet, every seventh with a hole): the "
          "benchmark's scaling model, also the CLI's sheet:N.");
    m.def("demo_model", &demoModel, "The embedded demo model: a vase, a trimmed plate and a filleted, drilled box (20 patches).");
    m.def("filleted_box", &filletedBox, py::arg("width") = 2.0, py::arg("depth") = 1.4, py::arg("height") = 0.8,
          py::arg("radius") = 0.25, py::arg("hole_radius") = 0.25, "A CAD-like test solid of 14 NURBS patches.");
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

}  // namespace nurbs_atlas::binding
