// The binding of the atlas: build_atlas and its options, the atlas, its textures, the UV check and
// the sewing pattern.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "nurbs_atlas/atlas.h"
#include "nurbs_atlas/options.h"
#include "nurbs_atlas/pattern.h"
#include "nurbs_atlas/run_context.h"

#include "binding.h"

namespace nurbs_atlas::binding {
namespace {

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

/// The chart of each patch of a stored atlas, after checking there is one texture and
/// one chart per patch of the model.
std::vector<int> chartsPerPatch(const Model& model, const TextureSet& textures, const IArray& patchChart) {
    const std::size_t n = model.patches.size();
    if (textures.textures.size() != n)
        throw InvalidInput({Problem{-1, {}, "textures", "one per patch (" + std::to_string(n) + ")",
                                    std::to_string(textures.textures.size()) + " textures"}});
    if (patchChart.ndim() != 1 || static_cast<std::size_t>(patchChart.shape(0)) != n)
        shapeError("patch_chart", "(" + std::to_string(n) + ",)", patchChart);
    return std::vector<int>(patchChart.data(), patchChart.data() + n);
}

/// The image's sides over its longer one (AtlasResult::extent) of a stored atlas's
/// texture_size (width, height in pixels); InvalidInput for a side that is not positive.
Eigen::Vector2d imageExtent(const std::array<int, 2>& size) {
    if (size[0] < 1 || size[1] < 1)
        throw InvalidInput({Problem{-1, {}, "texture_size", "(width, height) in pixels, both at least 1",
                                    "(" + std::to_string(size[0]) + ", " + std::to_string(size[1]) + ")"}});
    return textureExtent(size[0], size[1]);
}

py::dict atlasSummary(const AtlasResult& a) {
    py::dict d;
    d["patches"] = a.patches.size();
    d["charts"] = a.charts.size();
    d["seams"] = a.seams.seams.size();
    d["packing_efficiency"] = a.packingEfficiency;
    d["tiles"] = a.tiles;
    d["texture_size"] = py::make_tuple(a.textureWidth, a.textureHeight);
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

/// RunContext and the stored atlas's TextureSet.
void bindContextAndTextures(py::module_& m) {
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

}

/// The atlas (Atlas) and its layout pictures.
void bindAtlasResult(py::module_& m) {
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
        .def_property_readonly("atlas_scale", [](const AtlasResult& a) { return a.atlasScale; },
                               "atlas units (the image's longer side) per model unit")
        .def_property_readonly("texture_size", [](const AtlasResult& a) { return py::make_tuple(a.textureWidth, a.textureHeight); },
                               "(width, height) in pixels of the image (of one tile) it was packed for")
        .def("texels_per_mm", &AtlasResult::texelsPerMm, py::arg("model"),
             "Texture pixels per millimetre of the surface, the same on every chart (at the model's metres_per_unit).")
        .def_property_readonly("seam_states", [](const AtlasResult& a) {
            py::list out;
            for (SeamState st : a.seamStates) out.append(seamStateName(st));
            return out;
        }, "Per seam its state, as seams[k][\"state\"] names it (\"sewn\", \"cut (deformation)\", ...).")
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
          [](const Model& model, const TextureSet& textures, const IArray& patchChart, int size,
             const std::array<int, 2>& textureSize) {
              const std::vector<int> chart = chartsPerPatch(model, textures, patchChart);
              const Eigen::Vector2d extent = imageExtent(textureSize);
              std::string png;
              {
                  py::gil_scoped_release release;
                  const SeamGraph g = buildSeams(model);
                  png = layoutPng(g.boundaries, textures.textures, chart, size, 0, extent);
              }
              return py::bytes(png);
          },
          py::arg("model"), py::arg("textures"), py::arg("patch_chart"), py::arg("size") = 1024,
          py::arg("texture_size") = std::array<int, 2>{1, 1},
          "The layout of a stored atlas as PNG bytes, size pixels along the longer side of an image of "
          "texture_size (width, height: its aspect).");
}

/// The sewing pattern of a stored atlas, and the independent UV check of any mesh.
void bindPatternAndCheck(py::module_& m) {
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
          [](const Model& model, const TextureSet& textures, const IArray& patchChart, const py::sequence& seamStates,
             double atlasScale, const std::string& strictness, const std::array<double, 3>& direction,
             double rollWidth, double gap, double seamAllowance, const std::array<int, 2>& textureSize) {
              const std::vector<int> chart = chartsPerPatch(model, textures, patchChart);
              const Eigen::Vector2d extent = imageExtent(textureSize);
              std::vector<Problem> problems;
              auto check = [&](const char* field, double v, const char* expected) {
                  if (!(std::isfinite(v) && v >= 0.0 && v <= 1e6))
                      problems.push_back(Problem{-1, {}, field, expected, std::to_string(v)});
              };
              check("roll_width", rollWidth, "0 (no nesting) or a width in mm up to 1e6");
              check("gap", gap, "a gap in mm from 0 to 1e6");
              check("seam_allowance", seamAllowance, "an allowance in mm from 0 to 1e6");
              // Per seam its state by name (AtlasResult.seam_states), or by its number (SeamState's
              // values: 0 sewn, 1 to 5 the cuts), as an atlas stored in a .blend file may hold it.
              const int last = static_cast<int>(SeamState::CutAdjustment);
              std::string names;
              for (int v = 0; v <= last; ++v)
                  names += std::string(v ? ", " : "") + "\"" + seamStateName(static_cast<SeamState>(v)) + "\"";
              std::vector<SeamState> states;
              for (std::size_t k = 0; k < seamStates.size(); ++k) {
                  const py::object x = seamStates[k];
                  SeamState s = SeamState::Sewn;
                  if (py::isinstance<py::str>(x)) {
                      if (!parseSeamState(x.cast<std::string>(), s))
                          problems.push_back(Problem{-1, {}, "seam_states[" + std::to_string(k) + "]",
                                                     "a seam state (" + names + ")",
                                                     "'" + x.cast<std::string>() + "'"});
                  } else if (py::isinstance<py::int_>(x) && x.cast<long long>() >= 0 && x.cast<long long>() <= last) {
                      s = static_cast<SeamState>(x.cast<int>());
                  } else {
                      problems.push_back(Problem{-1, {}, "seam_states[" + std::to_string(k) + "]",
                                                 "a seam state's name, or its number 0 to " + std::to_string(last),
                                                 py::repr(x).cast<std::string>()});
                  }
                  states.push_back(s);
              }
              if (!problems.empty()) throw InvalidInput(std::move(problems));
              PatternOptions o;
              o.strictness = parseStrictness(strictness);
              o.direction = Eigen::Vector3d(direction[0], direction[1], direction[2]);
              o.rollWidthMm = rollWidth;
              o.gapMm = gap;
              o.seamAllowanceMm = seamAllowance;
              py::gil_scoped_release release;
              const SeamGraph g = buildSeams(model);
              if (g.seams.size() != states.size())
                  throw InvalidInput({Problem{-1, {}, "seam_states", std::to_string(g.seams.size()) +
                                              " states (the model's seams)", std::to_string(states.size())}});
              return buildPattern(model, g, states, atlasUnits(textures.textures, extent), chart, atlasScale, o);
          },
          py::arg("model"), py::arg("textures"), py::arg("patch_chart"), py::arg("seam_states"), py::arg("atlas_scale"),
          py::kw_only(), py::arg("strictness") = "NONE", py::arg("direction") = std::array<double, 3>{0, 0, 1},
          py::arg("roll_width") = 0.0, py::arg("gap") = 5.0, py::arg("seam_allowance") = 0.0,
          py::arg("texture_size") = std::array<int, 2>{1, 1},
          "The sewing pattern of a stored atlas (its seams are rebuilt from the model, deterministically): pieces at "
          "true size, nested on a roll roll_width mm wide when > 0, turned as the strictness allows, a seam allowance "
          "in mm. texture_size: the atlas's image (width, height) in pixels, whose aspect the textures' (u,v) carry.");

    m.def("uv_check",
          [](const DArray& positions, const DArray& uvs, const IArray& triangles, const IArray& trianglePatch,
             const IArray& patchChart, const py::object& measurePairs) {
              const UvMesh mesh = uvMeshFrom(positions, uvs, triangles);
              const py::ssize_t nt = triangles.shape(0);
              if (trianglePatch.ndim() != 1 || trianglePatch.shape(0) != nt)
                  shapeError("triangle_patch", "(" + std::to_string(nt) + ",)", trianglePatch);
              std::vector<int> tp(nt);
              const int patches = static_cast<int>(patchChart.ndim() == 1 ? patchChart.shape(0) : 0);
              for (py::ssize_t k = 0; k < nt; ++k) {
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
                  c = checkUvLayout(mesh.positions, mesh.uvs, mesh.triangles, tp, chart, sign, o);
              }
              return uvCheckDict(c);
          },
          py::arg("positions"), py::arg("uvs"), py::arg("triangles"), py::arg("triangle_patch"), py::arg("patch_chart"),
          py::arg("measure_pairs") = py::none(),
          "The independent UV check of any triangle mesh: overlapping triangle pairs within and between charts, flipped "
          "triangles (counter-clockwise expected), UV gaps where two patches of one chart meet in 3D along an edge "
          "(only between the patch pairs of measure_pairs (k, 2) when given: the sewn ones).");
}

/// The whole pipeline with the GIL released, on `context` or a context of its own.
AtlasResult runAtlas(const Model& model, const AtlasOptions& o, int threads, RunContext* context) {
    py::gil_scoped_release release;
    RunContext own(threads);
    return buildAtlas(model, o, context ? context : &own);  // ranges checked once, there (options.h)
}

/// build_atlas and the ranges of its options.
void bindBuild(py::module_& m) {
    m.def("build_atlas", &runAtlas, py::arg("model"), py::arg("options"), py::arg("threads") = 0,
          py::arg("context") = nullptr,
          "The whole pipeline with every option (AtlasOptions), GIL released; ValueError for bad input naming the "
          "patch and field (or the option), Cancelled when the context was cancelled.");
    m.def("build_atlas",
          [](const Model& model, const std::string& strictness, const std::array<double, 3>& direction, double threshold,
             int gridCells, int textureSize, int margin, int threads, RunContext* context, const std::string& solver,
             int diagonals, const std::string& pack, int tiles, int textureWidth, int textureHeight) {
              AtlasOptions o;
              // The paper solver as published (no fold prevention): solver='paper' is the
              // published algorithm's choice.
              o.flatten = flattenOptionsFrom(gridCells, solver, diagonals, parseSolver(solver) != FlattenSolver::Paper);
              o.pack.method = parsePackMethod(pack);
              o.charts.strictness = parseStrictness(strictness);
              o.charts.direction = Eigen::Vector3d(direction[0], direction[1], direction[2]);
              o.charts.threshold = threshold;
              o.pack.textureWidth = textureWidth > 0 ? textureWidth : textureSize;
              o.pack.textureHeight = textureHeight > 0 ? textureHeight : textureSize;
              o.pack.marginPixels = margin;
              o.pack.tiles = tiles;
              return runAtlas(model, o, threads, context);
          },
          py::arg("model"), py::arg("strictness") = "NONE", py::arg("direction") = std::array<double, 3>{0, 0, 1},
          py::arg("threshold") = 0.1, py::arg("grid_cells") = 16, py::arg("texture_size") = 2048, py::arg("margin") = 4,
          py::arg("threads") = 0, py::arg("context") = nullptr, py::arg("solver") = "newton", py::arg("diagonals") = 2,
          py::arg("pack") = "horizon", py::arg("tiles") = 1, py::arg("texture_width") = 0, py::arg("texture_height") = 0,
          "The whole pipeline (flatten, fit, seams, charts, pack) with the options an artist turns, by name "
          "(AtlasOptions for the rest), GIL released; ValueError for bad input naming the "
          "patch and field, Cancelled when the context was cancelled. solver='paper' (the paper solver as published, "
          "without fold prevention), diagonals=1 and pack='boxes' give the published algorithm's choices. tiles > 1 "
          "spreads the charts over that many UDIM tiles (1001, 1002, ... in rows of ten) at one texel density, "
          "texture_size being one tile's: a square of that many pixels, or texture_width x texture_height where "
          "given (the charts then fill (u,v) at square texels).");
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
}

}  // namespace

void bindAtlas(py::module_& m) {
    bindContextAndTextures(m);
    bindAtlasResult(m);
    bindPatternAndCheck(m);
    bindBuild(m);
}

}  // namespace nurbs_atlas::binding
