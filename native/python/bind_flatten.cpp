// The binding of the flattening and the mesh distortion measure.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/options.h"
#include "nurbs_atlas/run_context.h"

#include "binding.h"

namespace nurbs_atlas::binding {

FlattenOptions flattenOptionsFrom(int gridCells, const std::string& solver, int diagonals, bool preventFoldovers) {
    FlattenOptions o;
    o.gridCells = gridCells;
    o.solver = parseSolver(solver);
    if (diagonals < 0 || diagonals > 2) throw InvalidInput({Problem{-1, {}, "diagonals", "0, 1 or 2", std::to_string(diagonals)}});
    o.diagonals = static_cast<Diagonals>(diagonals);
    o.preventFoldovers = preventFoldovers;
    return o;
}

void bindFlatten(py::module_& m) {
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
              const UvMesh mesh = uvMeshFrom(positions, uvs, triangles);
              DistortionAccumulator acc;
              accumulateMesh(mesh.positions, mesh.uvs, mesh.triangles, acc);
              return metricsDict(acc.finish());
          },
          py::arg("positions"), py::arg("uvs"), py::arg("triangles"),
          "Stretch, area and angle distortion of any triangle mesh with UVs (the same definition as the continuous metrics).");

}

}  // namespace nurbs_atlas::binding
