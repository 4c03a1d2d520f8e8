#pragma once
// What the binding's areas share: the registration function of each area (module.cpp calls
// them in dependency order) and the few types and helpers more than one area uses.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "nurbs_atlas/flatten.h"
#include "nurbs_atlas/texture_fit.h"
#include "numpy_interop.h"

namespace nurbs_atlas::binding {

/// A list of texture NURBS (one per patch) that can be evaluated at many (u,v):
/// what an atlas mesh keeps so that a re-tessellation needs no new atlas.
struct TextureSet {
    std::vector<TextureSurface> textures;
    std::vector<int> orientation;  // winding of each patch's triangles
};

/// FlattenOptions from the binding's keywords (bind_flatten.cpp).
FlattenOptions flattenOptionsFrom(int gridCells, const std::string& solver, int diagonals, bool preventFoldovers);

void bindNurbs(py::module_& m);    ///< Surface, Curve2, Blender's knot rule
void bindModel(py::module_& m);    ///< Model, embedded models, readers of .bpt, tessellations
void bindCad(py::module_& m);      ///< CadImport, read_cad (only where Open CASCADE is built)
void bindOptions(py::module_& m);  ///< the stages' options as classes, their enums
void bindFlatten(py::module_& m);  ///< flatten, mesh_distortion
void bindAtlas(py::module_& m);    ///< RunContext, TextureSet, Atlas, Pattern, build_atlas, uv_check
void bindSubd(py::module_& m);     ///< subdivision surfaces (only where OpenSubdiv is built)

}  // namespace nurbs_atlas::binding
