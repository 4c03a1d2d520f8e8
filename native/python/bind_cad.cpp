// The binding of the CAD reader (Open CASCADE), built only with it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/cad.h"

#include "binding.h"

namespace nurbs_atlas::binding {

void bindCad(py::module_& m) {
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
}

}  // namespace nurbs_atlas::binding
