// The binding of the options every stage takes, as classes whose fields Python reads and
// writes (each field's meaning as its C++ comment says), so that a script reaches every
// option buildAtlas has; build_atlas(model, options) takes them whole.
#include <algorithm>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/options.h"

#include "binding.h"

namespace nurbs_atlas::binding {

namespace {

void bindEnums(py::module_& m) {
    py::enum_<Strictness>(m, "Strictness", "Alignment strictness: how strictly charts keep the main texture direction.")
        .value("NONE", Strictness::None, "patches turn freely; the direction is ignored")
        .value("WEAK", Strictness::Weak, "turns limited around the direction, by how well each patch can follow it")
        .value("STRONG", Strictness::Strong, "the direction is kept strictly");
    py::enum_<PackMethod>(m, "PackMethod", "How charts are packed into the atlas (pack.h).")
        .value("BOXES", PackMethod::Boxes, "the paper's: bounding boxes on shelves")
        .value("HORIZON", PackMethod::Horizon, "free placement up to 400 charts, the horizon beyond, and shelves; the tightest")
        .value("FREE", PackMethod::Free, "the charts' outlines on a raster, anywhere free");
    py::enum_<FlattenSolver>(m, "FlattenSolver", "The solver of the spring network (flatten.h).")
        .value("NEWTON", FlattenSolver::Newton, "Newton with a sparse LDLT and a line search")
        .value("PAPER", FlattenSolver::Paper, "the published one: each vertex relaxed against its 1-ring in turn");
    py::enum_<Diagonals>(m, "Diagonals", "Diagonal springs of each grid cell.")
        .value("NONE", Diagonals::None)
        .value("ONE", Diagonals::One, "the paper's worse variant")
        .value("TWO", Diagonals::Two);
}

/// "Name(field=repr, ...)" of a bound options object: its fields (the properties its class
/// binds, in the order bound), so that a field bound is a field shown.
std::string optionsRepr(const py::object& self) {
    const py::handle type = self.get_type();
    const py::object property = py::module_::import("builtins").attr("property");
    std::string out = type.attr("__name__").cast<std::string>() + "(";
    bool first = true;
    for (const auto item : type.attr("__dict__").attr("items")()) {
        const py::tuple kv = item.cast<py::tuple>();
        if (!py::isinstance(kv[1], property)) continue;
        const std::string name = kv[0].cast<std::string>();
        out += (first ? "" : ", ") + name + "=" + py::repr(self.attr(name.c_str())).cast<std::string>();
        first = false;
    }
    return out + ")";
}

void bindStageOptions(py::module_& m) {
    py::class_<FlattenOptions>(m, "FlattenOptions", "How each patch is flattened by its spring network (flatten.h).")
        .def(py::init<>())
        .def_readwrite("grid_cells", &FlattenOptions::gridCells, "cells per direction of the grid (paper: 16); 0: automatic")
        .def_readwrite("diagonals", &FlattenOptions::diagonals, "diagonal springs per cell")
        .def_readwrite("solver", &FlattenOptions::solver, "the solver")
        .def_readwrite("max_iterations", &FlattenOptions::maxIterations,
                       "Newton steps or Gauss-Seidel sweeps; 0: the solver's default")
        .def_readwrite("tolerance", &FlattenOptions::tolerance, "stop when a step lowers the energy by less than this, relatively")
        .def_readwrite("zero_length", &FlattenOptions::zeroLength,
                       "springs shorter than this x the grid's diagonal are dropped (poles, collapsed edges)")
        .def_readwrite("prevent_foldovers", &FlattenOptions::preventFoldovers,
                       "no cell of the fold-free start may fold; False: the paper's energy alone")
        .def("__repr__", &optionsRepr);
    py::class_<FitOptions>(m, "FitOptions", "How each patch's texture NURBS is fitted to its flattening (texture_fit.h).")
        .def(py::init<>())
        .def_readwrite("smoothness", &FitOptions::smoothness, "weight of the smoothness rows, relative to the data's")
        .def_readwrite("refine", &FitOptions::refine,
                       "insert knots where the patch's own cannot follow the flattening; False: the paper's identical knots")
        .def_readwrite("tolerance", &FitOptions::tolerance, "target largest fit error / size of the flattening")
        .def_readwrite("max_rounds", &FitOptions::maxRounds, "refinement rounds")
        .def("__repr__", &optionsRepr);
    py::class_<SeamOptions>(m, "SeamOptions", "How the patches' borders are sewn into seams (seams.h).")
        .def(py::init<>())
        .def_readwrite("sew_tolerance", &SeamOptions::sewTolerance,
                       "3D distance at which borders sew, x the larger patch's bounding-box diagonal")
        .def_readwrite("chord_tolerance", &SeamOptions::chordTolerance,
                       "a border polyline's deviation from its curve, x the patch's diagonal")
        .def_readwrite("samples_per_span", &SeamOptions::samplesPerSpan, "first segments per knot span of a border curve")
        .def_readwrite("max_refinement", &SeamOptions::maxRefinement,
                       "bisections of a segment that misses the chordal tolerance")
        .def("__repr__", &optionsRepr);
    py::class_<ChartOptions>(m, "ChartOptions", "How patches are sewn into charts (charts.h).")
        .def(py::init<>())
        .def_readwrite("strictness", &ChartOptions::strictness, "alignment strictness")
        .def_readwrite("direction", &ChartOptions::direction, "main texture direction on the model (the atlas's +V)")
        .def_readwrite("threshold", &ChartOptions::threshold,
                       "deformation threshold: area and angles of every chart within 1 + t on 95 % of its surface")
        .def_readwrite("remove_overlaps", &ChartOptions::removeOverlaps, "split charts whose patches overlap")
        .def_readwrite("overlap_tolerance", &ChartOptions::overlapTolerance,
                       "overlap area / smaller patch's area above which two patches overlap")
        .def_readwrite("adjust_rounds", &ChartOptions::adjustRounds, "adjustment rounds at most")
        .def_readwrite("adjust_tolerance", &ChartOptions::adjustTolerance, "stop when every sewn gap is below this x chart size")
        .def_readwrite("adjust_smoothness", &ChartOptions::adjustSmoothness,
                       "weight of the adjustment's smoothness rows relative to its data rows")
        .def_readwrite("relax_tolerance", &ChartOptions::relaxTolerance,
                       "a patch that moves less than this x its size is settled")
        .def("__repr__", &optionsRepr);
    py::class_<PackOptions>(m, "PackOptions", "How the charts are packed into the atlas (pack.h).")
        .def(py::init<>())
        .def_readwrite("method", &PackOptions::method, "the packer")
        .def_readwrite("allow_rotation", &PackOptions::allowRotation, "quarter turns (only with strictness none)")
        .def_readwrite("texture_width", &PackOptions::textureWidth, "pixels across the image (of one tile)")
        .def_readwrite("texture_height", &PackOptions::textureHeight, "pixels up the image (of one tile)")
        .def_property(
            "texture_size", [](const PackOptions& o) { return std::max(o.textureWidth, o.textureHeight); },
            [](PackOptions& o, int size) { o.textureWidth = o.textureHeight = size; },
            "a square image of this many pixels (of one tile): sets both sides; reads the longer")
        .def_readwrite("margin", &PackOptions::marginPixels, "pixels between charts (half of it to the border)")
        .def_readwrite("resolution", &PackOptions::resolution, "raster cells across the atlas (finer: tighter, slower)")
        .def_readwrite("tiles", &PackOptions::tiles, "UDIM tiles (1: the 0-1 square)")
        .def("__repr__", &optionsRepr);
}

}  // namespace

void bindOptions(py::module_& m) {
    bindEnums(m);
    bindStageOptions(m);
    py::class_<AtlasOptions>(m, "AtlasOptions",
                             "Every option of the atlas, by stage; build_atlas(model, options) takes them. "
                             "Nested options are changed in place: options.charts.threshold = 0.3.")
        .def(py::init<>())
        .def_readwrite("flatten", &AtlasOptions::flatten)
        .def_readwrite("fit", &AtlasOptions::fit)
        .def_readwrite("seams", &AtlasOptions::seams)
        .def_readwrite("charts", &AtlasOptions::charts)
        .def_readwrite("pack", &AtlasOptions::pack)
        .def("problems", [](const AtlasOptions& o) { return problemList(checkOptions(o)); },
             "Every option outside its range (atlas_option_ranges), as Model.validate gives problems (field, expected, "
             "found, message); empty when build_atlas takes them.")
        .def("__repr__", &optionsRepr);
}

}  // namespace nurbs_atlas::binding
