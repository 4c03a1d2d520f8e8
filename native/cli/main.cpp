// nurbs-atlas: the command line of NURBS Atlas.
#include <cstdio>
#ifdef __GLIBC__  // (defined by the C library headers above)
#include <malloc.h>
#endif
#include <cstring>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <algorithm>
#include <chrono>

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include "contain.h"
#include "serve.h"
#include "model_json.h"
#include "nurbs_atlas/atlas.h"
#ifdef NURBS_ATLAS_HAS_CAD
#include "nurbs_atlas/cad.h"
#endif
#ifdef NURBS_ATLAS_HAS_SUBD
#include "nurbs_atlas/subd.h"
#endif
#include "nurbs_atlas/io_bpt.h"
#include "nurbs_atlas/pattern.h"
#include "nurbs_atlas/json.h"
#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/options.h"
#include "nurbs_atlas/model_io.h"
#include "nurbs_atlas/texture_fit.h"
#include "nurbs_atlas/shapes.h"
#include "nurbs_atlas/tessellate.h"

namespace fs = std::filesystem;
using namespace nurbs_atlas;

namespace {

const char* kUsage =
    "usage: nurbs-atlas COMMAND [options]\n"
    "\n"
    "commands:\n"
    "  demo --out DIR [--resolution N]   run on the embedded demo model; writes model.json,\n"
    "                                    validation.json and tessellation.obj into DIR\n"
    "  flatten MODEL.bpt --out DIR       flatten every patch and fit its texture NURBS; writes\n"
    "        [--grid N] [--solver newton|paper] [--diagonals 0|1|2] [--threads N] [--allow-foldovers]\n"
    "                                    flatten.json (per patch and overall metrics) and\n"
    "                                    flattened.obj (patches side by side, vt = texture NURBS);\n"
    "                                    --allow-foldovers: the paper's energy alone (with --solver\n"
    "                                    paper, the published solver exactly)\n"
    "  atlas MODEL.bpt|.step|.iges|.brep|demo|box|cylinder|part|knob|closed --out DIR\n"
    "  atlas MESH.obj --subd [--level L] [--isolation K] --out DIR   (or subd-cube)\n"
    "                                    the texture atlas: flatten, fit, sew into charts, pack;\n"
    "        [--threshold X] [--strictness none|weak|strong] [--direction X,Y,Z]\n"
    "        [--grid N] [--threads N] [--resolution N] [--texture-size N] [--margin PX]\n"
    "        [--texture-width W] [--texture-height H] [--pack horizon|boxes] [--tiles N] [--no-split]\n"
    "                                    --subd: the mesh's Catmull-Clark limit surface through\n"
    "                                    OpenSubdiv, atlas.obj at subdivision level L (default 3)\n"
    "                                    writes atlas.json, atlas.obj (vt = texture NURBS), atlas.svg\n"
    "                                    and atlas.png (the layout at the image's aspect; with --tiles\n"
    "                                    N > 1 the charts spread over N UDIM tiles, one atlas.1001.png\n"
    "                                    ... per tile), pattern.svg (the sewing pattern at true size)\n"
    "                                    and checks the UVs independently\n"
    "  pattern MODEL|demo|... --out DIR [--format svg,dxf] [--roll-width MM] [--gap MM]\n"
    "        [--seam-allowance MM] [--unit-mm MM] [atlas options]\n"
    "                                    the sewing pattern of the atlas: every chart a piece at true\n"
    "                                    size (mm), nested on a roll --roll-width wide (gap default 5),\n"
    "                                    turned as --strictness allows (strong: grain along the roll or\n"
    "                                    reversed; weak: within the pieces' bound; none: any turn);\n"
    "                                    --unit-mm: millimetres per model unit (CAD files carry their\n"
    "                                    unit; other models default to metres);\n"
    "                                    writes pattern.svg, pattern.dxf, pattern.png and pattern.json\n"
    "  bench [--out DIR] [--models DIR] [--paper] [--quick] [--no-render] [--scaling 10,100,1000,10000]\n"
    "                                    the benchmark in headless Blender: every model (embedded, the teaset,\n"
    "                                    the CAD files of --models) ours against Blender's unwraps on the same\n"
    "                                    mesh, stage times, distortion, overlaps, pictures, scaling; writes\n"
    "                                    bench.md, bench.json and pictures/ into DIR (default out/bench)\n"
    "  bench-charts MODEL... [--copies N] chart generation time per stage on one thread for the models\n"
    "                                    side by side (N copies each), a benchmark, not a test\n"
    "  bench-flatten MODEL.bpt [--grid N] per-patch flatten time and energy, paper solver against\n"
    "                                    Newton, one thread, in one run (a benchmark, not a test)\n"
    "  read-cad FILE --out DIR [--deflection D]\n"
    "                                    read a CAD file as the add-on's import does: model.json,\n"
    "                                    report.json, shape.brep and (with --deflection) mesh.bin\n"
    "  mesh-brep SHAPE.brep --model MODEL.json --out DIR [--deflection D]\n"
    "                                    Open CASCADE's mesh of read-cad's shape.brep, positions from\n"
    "                                    the model: mesh.bin\n"
    "  serve                             for a host reading many files: requests on stdin, one a\n"
    "                                    line (a command's arguments, tab-separated), each run in a\n"
    "                                    fork; answers \"CODE SIGNAL LENGTH\" and its stderr (serve.h)\n"
    "  help                              this text\n"
    "\n"
    "options:\n"
    "  --out DIR         output folder (created if missing)\n"
    "  --resolution N    tessellation samples per knot span (default 8)\n"
    "  --timeout S       a CAD file is read in a child process that may take S seconds (default 900)\n"
    "  --memory-limit MB and allocate MB megabytes (default three quarters of the memory)\n";

struct Args {
    std::string command;
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;
};

Args parse(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) == 0) {
            std::string value;
            const bool flag = s == "--subd" || s == "--no-split" || s == "--allow-foldovers";  // options without a value
            if (!flag && i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) value = argv[++i];
            a.options[s.substr(2)] = value;
        } else if (a.command.empty()) {
            a.command = s;
        } else {
            a.positional.push_back(s);
        }
    }
    return a;
}

int intOption(const Args& a, const std::string& name, int fallback, int lo, int hi) {
    auto it = a.options.find(name);
    if (it == a.options.end()) return fallback;
    try {
        std::size_t used = 0;
        const int v = std::stoi(it->second, &used);
        if (used != it->second.size() || v < lo || v > hi) throw std::out_of_range("range");
        return v;
    } catch (const std::exception&) {
        throw std::invalid_argument("--" + name + ": expected a whole number from " + std::to_string(lo) +
                                    " to " + std::to_string(hi) + ", found '" + it->second + "'");
    }
}

double doubleOption(const Args& a, const std::string& name, double fallback, double lo, double hi) {
    auto it = a.options.find(name);
    if (it == a.options.end()) return fallback;
    try {
        std::size_t used = 0;
        const double v = std::stod(it->second, &used);
        if (used != it->second.size() || !(v >= lo && v <= hi)) throw std::out_of_range("range");
        return v;
    } catch (const std::exception&) {
        std::ostringstream expected;
        expected << "a number from " << lo << " to " << hi;
        throw std::invalid_argument("--" + name + ": expected " + expected.str() + ", found '" + it->second + "'");
    }
}

/// An atlas option by its name in the core's table (options.h), given as --name with dashes.
double rangedOption(const Args& a, const std::string& name, double fallback) {
    const OptionRange& r = atlasOptionRange(name);
    std::string flag = name;
    std::replace(flag.begin(), flag.end(), '_', '-');
    return r.whole ? intOption(a, flag, static_cast<int>(fallback), static_cast<int>(r.lo), static_cast<int>(r.hi))
                   : doubleOption(a, flag, fallback, r.lo, r.hi);
}

void writeFile(const fs::path& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + path.string());
}

Model readModel(const std::string& path) {
    const std::string ext = fs::path(path).extension().string();
    if (ext == ".bpt") return readBpt(path);
    if (path == "demo") return demoModel();
    if (path == "box") return filletedBox(2.0, 1.4, 0.8, 0.25, 0.25);
    if (path == "cylinder") return cylinderPatches(0.5, 1.0, 4);
    if (path.rfind("sheet:", 0) == 0) {
        std::size_t used = 0;
        int n = 0;
        try {
            n = std::stoi(path.substr(6), &used);
        } catch (const std::exception&) {
        }
        if (n < 1 || n > 1000000 || used != path.size() - 6)
            throw std::invalid_argument("'" + path + "': expected sheet:N with N patches from 1 to 1000000");
        return wavySheet(n);
    }
#ifdef NURBS_ATLAS_HAS_CAD
    if (isCadFile(path)) {
        cli::containedStage("reading it with Open CASCADE");
        Model m = readCad(path).model;
        cli::containedStage("working on the model read");
        return m;
    }
#endif
    throw std::invalid_argument("cannot read '" + path + "': expected a .bpt, .step, .iges or .brep file (or an embedded model: demo, box, cylinder, sheet:N)");
}

FlattenOptions flattenOptions(const Args& a) {
    FlattenOptions o;
    const OptionRange& grid = atlasOptionRange("grid_cells");
    o.gridCells = intOption(a, "grid", 16, static_cast<int>(grid.lo), static_cast<int>(grid.hi));
    o.diagonals = static_cast<Diagonals>(intOption(a, "diagonals", 2, 0, 2));
    if (a.options.count("solver")) o.solver = parseSolver(a.options.at("solver"));
    o.preventFoldovers = !a.options.count("allow-foldovers");
    return o;
}

int runFlatten(const Args& a) {
    if (a.positional.empty()) throw std::invalid_argument("flatten: expected a model file");
    const Model model = readModel(a.positional[0]);
    const FlattenOptions opt = flattenOptions(a);
    auto out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/flatten");
    fs::create_directories(out);
    RunContext ctx(intOption(a, "threads", 0, 0, 256));
    const auto t0 = std::chrono::steady_clock::now();
    const ModelTexture result = textureModel(model, opt, {}, &ctx);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    JsonWriter w;
    w.beginObject().field("model", a.positional[0]).field("patches", model.patches.size()).field("seconds", seconds);
    w.key("per_patch").beginArray();
    int folds = 0;
    for (std::size_t i = 0; i < model.patches.size(); ++i) {
        const FlattenResult& f = result.patches[i].flat;
        const FitResult& fit = result.patches[i].fit;
        folds += f.foldovers;
        w.beginObject().field("name", model.patches[i].name).field("energy", f.energy)
            .field("start_energy", f.startEnergy).field("iterations", f.iterations)
            .field("converged", f.converged).field("grid_foldovers", f.foldovers)
            .field("dropped_springs", f.droppedSprings).field("fit_max_error", fit.maxError)
            .field("fit_rms_error", fit.rmsError).field("inserted_knots_u", fit.insertedKnotsU)
            .field("inserted_knots_v", fit.insertedKnotsV).field("seconds", f.seconds);
        w.key("metrics");
        writeJson(w, result.patches[i].metrics);
        w.endObject();
    }
    w.endArray();
    const DistortionMetrics& total = result.overall;
    w.key("overall");
    writeJson(w, total);
    w.endObject();
    writeFile(out / "flatten.json", w.str());
    // Patches side by side, each UV from its texture NURBS, normalised into [0,1]².
    const Tessellation t = tessellateGrid(model, intOption(a, "resolution", 8, 1, 256));
    std::vector<Eigen::Vector2d> uv(t.positions.size());
    std::vector<Eigen::Vector2d> lo(model.patches.size(), Eigen::Vector2d::Constant(INFINITY)), hi(lo.size(), -lo[0]);
    for (std::size_t v = 0; v < uv.size(); ++v) {
        const int p = t.vertexPatch[v];
        uv[v] = result.patches[p].fit.texture.evaluatePoint(t.parameters[v].x(), t.parameters[v].y());
        lo[p] = lo[p].cwiseMin(uv[v]);
        hi[p] = hi[p].cwiseMax(uv[v]);
    }
    double x = 0.0, height = 0.0;
    std::vector<double> offset(lo.size());
    for (std::size_t p = 0; p < lo.size(); ++p) {
        offset[p] = x - lo[p].x();
        x += (hi[p] - lo[p]).x() * 1.05;
        height = std::max(height, (hi[p] - lo[p]).y());
    }
    const double scale = 1.0 / std::max(x, height);
    for (std::size_t v = 0; v < uv.size(); ++v) {
        const int p = t.vertexPatch[v];
        uv[v] = Eigen::Vector2d((uv[v].x() + offset[p]) * scale, (uv[v].y() - lo[p].y()) * scale);
    }
    writeFile(out / "flattened.obj", toObj(t, model, &uv));
    std::printf("%zu patches in %.3f s: L2 stretch %.4f, Linf %.3f, area distortion mean %.4f, angle mean %.4f, "
                "grid fold-overs %d, texture fold-over samples %ld\n",
                model.patches.size(), seconds, total.l2Stretch, total.lInfStretch, total.areaMean, total.angleMean, folds,
                total.foldovers);
    std::cout << "  " << (out / "flatten.json").string() << "\n  " << (out / "flattened.obj").string() << "\n";
    return 0;
}

int runBenchFlatten(const Args& a) {
    if (a.positional.empty()) throw std::invalid_argument("bench-flatten: expected a model file");
    const Model model = readModel(a.positional[0]);
    validateOrThrow(model);
    // Each solver fold-free (the default) and on the paper's energy alone (fold
    // prevention off: the paper solver exactly as published). Newton's time is the best
    // of three runs (it is a few ms, and this machine's scheduler adds noise of the same
    // size); the paper solver's, of one.
    FlattenOptions newton = flattenOptions(a), paper = newton;
    newton.solver = FlattenSolver::Newton;
    paper.solver = FlattenSolver::Paper;
    newton.preventFoldovers = paper.preventFoldovers = true;  // both modes run, whatever --allow-foldovers says
    FlattenOptions newtonFree = newton, paperFree = paper;
    newtonFree.preventFoldovers = paperFree.preventFoldovers = false;
    auto best = [](const Patch& p, const FlattenOptions& o) {
        FlattenResult r = flattenPatch(p, o);
        for (int k = 0; k < 2; ++k) r.seconds = std::min(r.seconds, flattenPatch(p, o).seconds);
        return r;
    };
    double tp = 0, tpf = 0, tn = 0, tnf = 0;
    std::vector<double> times, timesFree;
    int lower = 0, lowerFree = 0;
    std::printf("%-10s | %-30s | %-30s || %-30s | %-30s\n", "", "fold-free: paper", "fold-free: newton",
                "energy only: paper (published)", "energy only: newton");
    std::printf("%-10s | %10s %8s %6s %3s | %10s %8s %6s %3s || %10s %8s %6s %3s | %10s %8s %6s %3s\n", "patch", "energy", "ms",
                "sweeps", "fo", "energy", "ms", "steps", "fo", "energy", "ms", "sweeps", "fo", "energy", "ms", "steps", "fo");
    for (const Patch& p : model.patches) {
        const FlattenResult rp = flattenPatch(p, paper), rpf = flattenPatch(p, paperFree);
        const FlattenResult rn = best(p, newton), rnf = best(p, newtonFree);
        tp += rp.seconds;
        tpf += rpf.seconds;
        tn += rn.seconds;
        tnf += rnf.seconds;
        times.push_back(rn.seconds);
        timesFree.push_back(rnf.seconds);
        lower += rn.energy <= rp.energy * (1 + 1e-9);
        lowerFree += rnf.energy <= rpf.energy * (1 + 1e-9);
        auto cols = [](const FlattenResult& r) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%10.6g %8.2f %6d %3d", r.energy, r.seconds * 1e3, r.iterations, r.foldovers);
            return std::string(buf);
        };
        std::printf("%-10s | %s | %s || %s | %s\n", p.name.c_str(), cols(rp).c_str(), cols(rn).c_str(), cols(rpf).c_str(),
                    cols(rnf).c_str());
    }
    const double n = static_cast<double>(model.patches.size());
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v.empty() ? 0.0 : (v[(v.size() - 1) / 2] + v[v.size() / 2]) / 2;
    };
    std::printf("fold-free:   paper %.3f ms, newton %.3f ms per patch (median %.3f ms): %.1fx; newton energy <= paper on %d / %zu\n",
                tp / n * 1e3, tn / n * 1e3, median(times) * 1e3, tp / tn, lower, model.patches.size());
    std::printf("energy only: paper %.3f ms, newton %.3f ms per patch (median %.3f ms): %.1fx; newton energy <= paper on %d / %zu\n",
                tpf / n * 1e3, tnf / n * 1e3, median(timesFree) * 1e3, tpf / tnf, lowerFree, model.patches.size());
    return 0;
}

AtlasOptions atlasOptions(const Args& a) {
    AtlasOptions o;
    o.flatten = flattenOptions(a);
    o.charts.threshold = rangedOption(a, "threshold", o.charts.threshold);
    if (a.options.count("strictness")) o.charts.strictness = parseStrictness(a.options.at("strictness"));
    if (a.options.count("direction")) {
        const std::string s = a.options.at("direction");
        Eigen::Vector3d d;
        char c1 = 0, c2 = 0;
        std::istringstream in(s);
        if (!(in >> d.x() >> c1 >> d.y() >> c2 >> d.z()) || c1 != ',' || c2 != ',' || !d.allFinite() || d.norm() == 0.0)
            throw std::invalid_argument("--direction: expected a non-zero vector X,Y,Z, found '" + s + "'");
        o.charts.direction = d;
    }
    if (a.options.count("pack")) o.pack.method = parsePackMethod(a.options.at("pack"));
    // --texture-size N: an N x N image; --texture-width and --texture-height set one side each.
    const int size = static_cast<int>(rangedOption(a, "texture_size", o.pack.textureWidth));
    o.pack.textureWidth = static_cast<int>(rangedOption(a, "texture_width", size));
    o.pack.textureHeight = static_cast<int>(rangedOption(a, "texture_height", size));
    o.pack.tiles = static_cast<int>(rangedOption(a, "tiles", o.pack.tiles));
    o.pack.marginPixels = static_cast<int>(rangedOption(a, "margin", o.pack.marginPixels));
    return o;
}

PatternOptions patternOptions(const Args& a, const AtlasOptions& atlas) {
    PatternOptions o;
    o.strictness = atlas.charts.strictness;
    o.direction = atlas.charts.direction;
    o.rollWidthMm = doubleOption(a, "roll-width", 0.0, 0.0, 1e6);
    o.gapMm = doubleOption(a, "gap", o.gapMm, 0.0, 1e4);
    o.seamAllowanceMm = doubleOption(a, "seam-allowance", 0.0, 0.0, 1e4);
    return o;
}

/// The model of `atlas` and `pattern`: a file, an embedded model, or a subdivision mesh.
struct Input {
    Model model;
    std::vector<int> subdSegments;  ///< a subdivision surface: segments per patch at its level
#ifdef NURBS_ATLAS_HAS_CAD
    std::unique_ptr<CadImport> cad;
#endif
};

Input readInput(const Args& a, const char* command) {
    if (a.positional.empty()) throw std::invalid_argument(std::string(command) + ": expected a model file");
    std::string path = a.positional[0];
#ifdef NURBS_ATLAS_HAS_CAD
    if (path == "part" || path == "knob" || path == "closed") {  // the embedded CAD models, built with Open CASCADE
        const fs::path dir = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/atlas");
        fs::create_directories(dir);
        const std::string name = path;
        path = (dir / (name + ".brep")).string();
        if (name == "part") writeCadDemoPart(path);
        else if (name == "knob") writeCadRevolvedPart(path);
        else writeCadClosedFaces(path);
    }
#endif
    Input in;
    Model& model = in.model;
    std::vector<int>& subdSegments = in.subdSegments;
#ifdef NURBS_ATLAS_HAS_CAD
    std::unique_ptr<CadImport>& cad = in.cad;
    if (isCadFile(path)) {
        const auto t0 = std::chrono::steady_clock::now();
        cli::containedStage("reading it with Open CASCADE");
        cad = std::make_unique<CadImport>(readCad(path));
        cli::containedStage("building the atlas");
        std::printf("%s: %d faces (%d trimmed) read in %.3f s, %zu skipped\n", cad->format.c_str(), cad->faces,
                    cad->trimmedFaces, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                    cad->skipped.size());
        int coloured = 0;
        for (const Patch& p : cad->model.patches) coloured += p.hasColour;
        std::printf("  topology: %zu pairs of faces share an edge; %d faces coloured; %d pcurves rebuilt\n",
                    cad->model.adjacency.size(), coloured, cad->repairedPcurves);
        for (const auto& sk : cad->skipped) std::printf("  face %d skipped: %s\n", sk.face, sk.reason.c_str());
        if (cad->splitFaces > 0) {
            std::map<int, int> patchesOfFace;
            for (const Patch& p : cad->model.patches) ++patchesOfFace[p.sourceId];
            int pieces = 0;
            for (const auto& [face, n] : patchesOfFace) pieces += n > 1 ? n : 0;
            std::printf("  %d closed faces cut into %d pieces of at most a quarter turn\n", cad->splitFaces, pieces);
        }
        for (const auto& note : cad->splitNotes) std::printf("  %s\n", note.c_str());
        model = cad->model;
    } else
#endif
#ifdef NURBS_ATLAS_HAS_SUBD
    if (a.options.count("subd") || path == "subd-cube") {
        // A polygon mesh's Catmull–Clark limit surface, one NURBS patch per ptex face.
        const auto t0 = std::chrono::steady_clock::now();
        SubdOptions so;
        so.isolationLevel = intOption(a, "isolation", 2, 1, 6);
        const SubdMesh mesh = path == "subd-cube" ? subdCube() : readObjMesh(path);
        const SubdModel sm = subdivisionModel(mesh, so);
        std::printf("subdivision: %zu vertices, %zu faces -> %zu patches (%d refined around irregular vertices) in "
                    "%.3f s, fit to OpenSubdiv's limit within %.1e of the size\n",
                    mesh.vertices.size(), mesh.faceSizes.size(), sm.model.patches.size(), sm.irregularFaces,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), sm.maxFitError);
        model = sm.model;
        subdSegments = subdivisionSegments(sm, intOption(a, "level", 3, 0, 8));
    } else
#endif
    {
        // Patches closed on themselves are cut into 4 pieces per closed direction first.
        model = a.options.count("no-split") ? readModel(path) : splitClosedPatches(readModel(path), 4);
    }
    return in;
}

int runAtlas(const Args& a) {
    Input in = readInput(a, "atlas");
    const Model& model = in.model;
    const std::vector<int>& subdSegments = in.subdSegments;
#ifdef NURBS_ATLAS_HAS_CAD
    const std::unique_ptr<CadImport>& cad = in.cad;
#endif
    const AtlasOptions opt = atlasOptions(a);
    auto out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/atlas");
    fs::create_directories(out);
    RunContext ctx(intOption(a, "threads", 0, 0, 256));
    const AtlasResult atlas = buildAtlas(model, opt, &ctx);
    AtlasMesh mesh;
#ifdef NURBS_ATLAS_HAS_CAD
    if (cad) {
        // Open CASCADE's trimmed, watertight mesh, refined to carry the texture; UVs from the
        // texture NURBS at its (u,v).
        mesh = atlasMeshOf(tessellateCad(*cad, 1e-3), model, atlas, true);
    } else
#endif
        mesh = !subdSegments.empty() ? atlasMeshOf(tessellateUniform(model, subdSegments), model, atlas)
                              : atlasMesh(model, atlas, intOption(a, "resolution", 8, 1, 256));
    const UvCheck check = checkAtlasMesh(atlas, mesh);
    writeFile(out / "atlas.json", atlasJson(model, atlas));
    writeFile(out / "atlas.obj", toObj(mesh.mesh, model, &mesh.uvs));
    writeFile(out / "atlas.svg", layoutSvg(atlas));
    // One layout per UDIM tile, named as Blender names a tiled image's files.
    std::vector<std::string> written = {"atlas.json", "atlas.obj", "atlas.svg"};
    for (int t = 0; t < atlas.tiles; ++t) {
        written.push_back(atlas.tiles == 1 ? "atlas.png" : "atlas." + std::to_string(1001 + t) + ".png");
        writeFile(out / written.back(), layoutPng(atlas, 1024, t));
    }
    written.push_back("pattern.svg");
    writeFile(out / "pattern.svg", sewingPatternSvg(model, atlas, patternOptions(a, opt)));
    const auto& m = atlas.overall;
    std::printf("%zu patches -> %zu charts (%d seams: %d cut by deformation, %d by overlap, %d by orientation, %d by adjustment) in %.3f s\n",
                model.patches.size(), atlas.charts.size(), static_cast<int>(atlas.seams.seams.size()),
                atlas.chartStats.cuts, atlas.chartStats.overlapCuts, atlas.chartStats.orientationCuts, atlas.chartStats.adjustmentCuts,
                atlas.seconds.total);
    std::printf("  L2 stretch %.4f, Linf %.3f, area distortion mean %.4f, angle mean %.4f, fold-over samples %ld\n",
                m.l2Stretch, m.lInfStretch, m.areaMean, m.angleMean, m.foldovers);
    std::printf("  packing efficiency %.3f, max sewn gap %.2e of chart size\n", atlas.packingEfficiency,
                atlas.chartStats.maxGapAfter);
    std::printf("  UV check on %ld triangles: overlaps within charts %ld, between charts %ld, flipped %ld, "
                "max seam gap %.2e\n",
                check.triangles, check.overlapsWithinCharts, check.overlapsBetweenCharts, check.flipped,
                check.maxSeamGap);
    if (!check.overlappingPatches.empty()) {
        std::printf("  overlapping patch pairs:");
        for (const auto& pq : check.overlappingPatches) std::printf(" %d-%d", pq[0], pq[1]);
        std::printf("\n");
    }
    std::printf("  time: flatten %.3f, fit %.3f, seams %.3f, placement %.3f, segmentation %.3f, overlap %.3f, "
                "adjust %.3f, pack %.3f s\n",
                atlas.seconds.flatten, atlas.seconds.fit, atlas.seconds.seams, atlas.seconds.placement,
                atlas.seconds.segmentation, atlas.seconds.overlap, atlas.seconds.adjust, atlas.seconds.pack);
    for (const std::string& f : written) std::cout << "  " << (out / f).string() << "\n";
    return 0;
}

int runPattern(const Args& a) {
    Input in = readInput(a, "pattern");
    if (a.options.count("unit-mm")) in.model.metresPerUnit = doubleOption(a, "unit-mm", 1000.0, 1e-9, 1e9) / 1000.0;
    const AtlasOptions opt = atlasOptions(a);
    const PatternOptions po = patternOptions(a, opt);
    bool svg = true, dxf = true;
    if (a.options.count("format")) {
        svg = dxf = false;
        std::istringstream list(a.options.at("format"));
        for (std::string f; std::getline(list, f, ',');) {
            if (f == "svg") svg = true;
            else if (f == "dxf") dxf = true;
            else throw std::invalid_argument("--format: expected svg, dxf or svg,dxf, found '" + a.options.at("format") + "'");
        }
    }
    auto out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/pattern");
    fs::create_directories(out);
    RunContext ctx(intOption(a, "threads", 0, 0, 256));
    const AtlasResult atlas = buildAtlas(in.model, opt, &ctx);
    const auto t0 = std::chrono::steady_clock::now();
    const Pattern pattern = buildPattern(in.model, atlas, po, &ctx);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<std::string> written;
    if (svg) {
        writeFile(out / "pattern.svg", patternSvg(pattern, po));
        written.push_back("pattern.svg");
    }
    if (dxf) {
        writePatternDxf(pattern, (out / "pattern.dxf").string());
        written.push_back("pattern.dxf");
    }
    writeFile(out / "pattern.png", patternPng(pattern, 1024));
    writeFile(out / "pattern.json", patternJson(pattern));
    written.insert(written.end(), {"pattern.png", "pattern.json"});
    double area = 0.0, cut = 0.0;
    for (const auto& p : pattern.pieces) {
        area += p.area;
        cut += p.cutArea;
    }
    std::printf("%zu patches -> %zu pieces, %d labelled cut seams, %.0f mm² inside the sewing lines", in.model.patches.size(),
                pattern.pieces.size(), pattern.cutSeams, area);
    if (po.seamAllowanceMm > 0.0) std::printf(", %.0f mm² with a %.1f mm seam allowance", cut, po.seamAllowanceMm);
    std::printf("\n");
    if (pattern.nested)
        std::printf("  nested on a roll %.1f mm wide: %.1f mm used, yield %.3f (gap %.1f mm, strictness %s) in %.3f s\n",
                    pattern.width, pattern.length, pattern.yield, po.gapMm,
                    po.strictness == Strictness::None ? "none" : po.strictness == Strictness::Weak ? "weak" : "strong",
                    seconds);
    else
        std::printf("  in the atlas' layout, %.1f mm square: yield %.3f\n", pattern.width, pattern.yield);
    for (const auto& f : written) std::cout << "  " << (out / f).string() << "\n";
    return 0;
}

int runBenchCharts(const Args& a) {
    if (a.positional.empty()) throw std::invalid_argument("bench-charts: expected model files");
    const int copies = intOption(a, "copies", 1, 1, 1000);
    Model model;
    double offset = 0.0;
    for (int c = 0; c < copies; ++c)
        for (const std::string& path : a.positional) {
            Model part = readModel(path);
            Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
            for (const auto& p : part.patches)
                for (const auto& x : p.surface.points) {
                    lo = lo.cwiseMin(x);
                    hi = hi.cwiseMax(x);
                }
            for (auto& p : part.patches) {
                for (auto& x : p.surface.points) x.x() += offset - lo.x();
                model.patches.push_back(std::move(p));
            }
            offset += (hi - lo).x() * 1.2 + 1e-3;
        }
    RunContext one(1);
    const AtlasResult atlas = buildAtlas(model, atlasOptions(a), &one);
    const auto& t = atlas.seconds;
    const double charts = t.placement + t.segmentation + t.overlap + t.adjust;
    std::printf("%zu patches, %zu seams -> %zu charts on one thread\n", model.patches.size(), atlas.seams.seams.size(),
                atlas.charts.size());
    std::printf("  flatten %.3f s, fit %.3f s, seams %.3f s, placement %.3f s, segmentation %.3f s, overlap %.3f s, "
                "adjust %.3f s, pack %.3f s, metrics %.3f s, total %.3f s\n",
                t.flatten, t.fit, t.seams, t.placement, t.segmentation, t.overlap, t.adjust, t.pack, t.metrics, t.total);
    std::printf("  chart generation (placement + segmentation + overlap + adjust): %.3f s; L2 %.4f, Linf %.3f\n", charts,
                atlas.overall.l2Stretch, atlas.overall.lInfStretch);
    return 0;
}

// This process's own peak resident memory: VmHWM belongs to its address space, while
// getrusage's ru_maxrss survives exec and would report the parent's (Blender's) peak.
long peakRssBytes() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6) * 1024;  // kB
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<long>(u.ru_maxrss) * 1024;
}

// One pipeline run on a generated model, its figures as one JSON line on stdout: the
// scaling part of the benchmark runs it once per size in its own process, so that the
// peak memory is this run's alone.
int runBenchScale(const Args& a) {
    if (a.positional.empty()) throw std::invalid_argument("bench-scale: expected a model (e.g. sheet:1000)");
    const Model model = readModel(a.positional[0]);
    RunContext ctx(intOption(a, "threads", 0, 0, 256));
    const auto t0 = std::chrono::steady_clock::now();
    const AtlasResult atlas = buildAtlas(model, atlasOptions(a), &ctx);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& t = atlas.seconds;
    JsonWriter w;
    w.beginObject().field("model", a.positional[0]).field("patches", model.patches.size())
        .field("seams", atlas.seams.seams.size()).field("charts", atlas.charts.size()).field("threads", ctx.threads())
        .field("wall_seconds", wall).field("peak_rss_bytes", peakRssBytes())
        .field("l2_stretch", atlas.overall.l2Stretch).field("linf_stretch", atlas.overall.lInfStretch)
        .field("packing_efficiency", atlas.packingEfficiency);
    w.key("seconds").beginObject().field("flatten", t.flatten).field("fit", t.fit).field("seams", t.seams)
        .field("placement", t.placement).field("segmentation", t.segmentation).field("overlap", t.overlap)
        .field("adjust", t.adjust).field("pack", t.pack).field("metrics", t.metrics).field("total", t.total).endObject();
    w.endObject();
    std::cout << w.str() << std::endl;
    return 0;
}

#ifdef NURBS_ATLAS_HAS_CAD
/// A mesh as arrays: the 8 bytes "NAMESH1\0", int64 vertices n and triangles m, then
/// float64 positions n×3 and parameters n×2, int32 vertex patches n, triangles m×3 and
/// triangle patches m, little-endian (core/cad_process.py reads it).
void writeMeshBin(const fs::path& path, const Tessellation& t) {
    std::ofstream f(path, std::ios::binary);
    const std::int64_t nv = static_cast<std::int64_t>(t.positions.size()), nt = static_cast<std::int64_t>(t.triangles.size());
    f.write("NAMESH1", 8);
    f.write(reinterpret_cast<const char*>(&nv), 8);
    f.write(reinterpret_cast<const char*>(&nt), 8);
    for (const auto& p : t.positions) f.write(reinterpret_cast<const char*>(p.data()), 24);
    for (const auto& p : t.parameters) f.write(reinterpret_cast<const char*>(p.data()), 16);
    for (int v : t.vertexPatch) f.write(reinterpret_cast<const char*>(&v), 4);
    for (const auto& tri : t.triangles) f.write(reinterpret_cast<const char*>(tri.data()), 12);
    for (int v : t.trianglePatch) f.write(reinterpret_cast<const char*>(&v), 4);
    if (!f) throw std::runtime_error("cannot write " + path.string());
}

std::string readText(const std::string& path, const char* what) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::invalid_argument(std::string(what) + ": cannot open " + path);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// mesh-brep SHAPE.brep --model MODEL.json --out DIR [--deflection D]: Open CASCADE's mesh
/// of a shape kept as read-cad's shape.brep, positions from the model (Model.to_json text,
/// scaled as the host holds it), as mesh.bin: Generate and Retessellate in the add-on on an
/// imported CAD object, run as a child process like the import.
int runMeshBrep(const Args& a) {
    if (a.positional.size() != 1) throw std::invalid_argument("mesh-brep: expected one .brep file");
    if (!a.options.count("model") || !a.options.count("out"))
        throw std::invalid_argument("mesh-brep: expected --model MODEL.json and --out DIR");
    const Model model = cli::modelFromJson(readText(a.options.at("model"), "mesh-brep --model"));
    const std::string brep = readText(a.positional[0], "mesh-brep");
    const fs::path out = a.options.at("out");
    fs::create_directories(out);
    cli::containedStage("meshing it with Open CASCADE");
    const Tessellation t = tessellateBrep(brep, model, doubleOption(a, "deflection", 1e-3, 1e-6, 1.0));
    cli::containedStage("writing the mesh");
    writeMeshBin(out / "mesh.bin", t);
    return 0;
}

/// read-cad FILE --out DIR [--deflection D]: what the add-on's import needs of a CAD file,
/// read in this process (the add-on runs it as a child, so Open CASCADE's faults stay out of
/// Blender): model.json (the model, as Model.to_json), report.json (faces, trimmed faces,
/// format, skipped faces and why, pcurves rebuilt), shape.brep (the converted faces) and,
/// with --deflection, mesh.bin (Open CASCADE's mesh, writeMeshBin).
int runReadCad(const Args& a) {
    if (a.positional.size() != 1) throw std::invalid_argument("read-cad: expected one CAD file");
    if (!a.options.count("out")) throw std::invalid_argument("read-cad: expected --out DIR");
    const std::string path = a.positional[0];
    const fs::path out = a.options.at("out");
    fs::create_directories(out);
    cli::containedStage("reading it with Open CASCADE");
    const CadImport cad = readCad(path);
    cli::containedStage("writing what was read");
    writeFile(out / "model.json", modelToJson(cad.model));
    {
        JsonWriter w;
        w.beginObject().field("faces", cad.faces).field("trimmed_faces", cad.trimmedFaces).field("format", cad.format)
            .field("repaired_pcurves", cad.repairedPcurves).field("split_faces", cad.splitFaces)
            .key("skipped").beginArray();
        for (const auto& sk : cad.skipped) w.beginArray().value(sk.face).value(sk.reason).endArray();
        w.endArray().key("split_notes").beginArray();
        for (const auto& note : cad.splitNotes) w.value(note);
        w.endArray().endObject();
        writeFile(out / "report.json", w.str());
    }
    writeFile(out / "shape.brep", cadShapeBrep(cad));
    if (a.options.count("deflection")) {
        const double deflection = doubleOption(a, "deflection", 1e-3, 1e-6, 1.0);
        cli::containedStage("meshing it with Open CASCADE");
        const Tessellation t = tessellateCad(cad, deflection);
        cli::containedStage("writing the mesh");
        writeMeshBin(out / "mesh.bin", t);
    }
    return 0;
}
#endif

// The benchmark runs inside headless Blender (its Unwrap, Smart UV Project and Lightmap
// Pack are measured beside ours on the same mesh): this command only starts it with
// bench/run.py from the source tree and passes the options on.
int runBench(int argc, char** argv) {
    const fs::path source = NURBS_ATLAS_SOURCE_DIR;
    const fs::path script = source / "bench" / "run.py";
    if (!fs::exists(script)) throw std::runtime_error("bench: expected the benchmark script at " + script.string());
    const char* blender = std::getenv("BLENDER");
    std::vector<std::string> cmd = {blender && *blender ? blender : "blender", "-b", "--factory-startup",
                                    "--python-exit-code", "1", "--python", script.string(), "--",
                                    "--addon-dir", (source / "addon").string()};
    for (int i = 2; i < argc; ++i) cmd.emplace_back(argv[i]);
    std::vector<char*> args;
    for (auto& c : cmd) args.push_back(c.data());
    args.push_back(nullptr);
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) setenv("NURBS_ATLAS_CLI", self.c_str(), 0);
    execvp(args[0], args.data());
    throw std::runtime_error(std::string("bench: cannot start Blender ('") + args[0] + "'): " + std::strerror(errno) +
                             "; set BLENDER to its path");
}

int runDemo(const Args& a) {
    auto out = a.options.count("out") ? fs::path(a.options.at("out")) : fs::path("out/demo");
    const int resolution = intOption(a, "resolution", 8, 1, 256);
    fs::create_directories(out);
    const Model model = demoModel();
    const auto problems = validate(model);
    writeFile(out / "model.json", modelToJson(model));
    writeFile(out / "validation.json", problemsToJson(problems));
    const Tessellation t = tessellateGrid(model, resolution);
    writeFile(out / "tessellation.obj", toObj(t, model));
    std::cout << "demo model: " << model.patches.size() << " patches, "
              << (problems.empty() ? "valid" : std::to_string(problems.size()) + " problems") << "\n"
              << "  " << (out / "model.json").string() << "        the model (NURBS, trims)\n"
              << "  " << (out / "validation.json").string() << "   its validation report\n"
              << "  " << (out / "tessellation.obj").string() << "  tessellation, " << t.triangles.size()
              << " triangles, vt = (u,v)\n";
    for (const auto& p : problems) std::cerr << p.message() << "\n";
    return problems.empty() ? 0 : 1;
}

}  // namespace

namespace {
/// Whether runArgs runs this command line's work in a contained child process (a command on
/// a CAD file): then only its waiting runs in the caller.
bool containedCommand(const std::string& command, const std::vector<std::string>& positional) {
#ifdef NURBS_ATLAS_HAS_CAD
    if (command == "atlas" || command == "pattern" || command == "flatten" || command == "bench-charts" ||
        command == "read-cad" || command == "mesh-brep")
        return std::any_of(positional.begin(), positional.end(), [](const std::string& f) { return isCadFile(f); });
#endif
    return false;
}
/// A server request as a command line: `program`, then `arguments` (which it points into),
/// then a null.
std::vector<char*> commandLine(char* program, const std::vector<std::string>& arguments) {
    std::vector<char*> v = {program};
    for (const auto& x : arguments) v.push_back(const_cast<char*>(x.c_str()));
    v.push_back(nullptr);
    return v;
}
int reported(const std::function<int()>& f);
int dispatch(const Args& args, int argc, char** argv);
/// Runs one command line: a CAD job contained in a child process, any other directly.
int runArgs(const Args& args, int argc, char** argv);
}

int main(int argc, char** argv) {
#ifdef __GLIBC__
    // Per patch the solvers allocate and free a few hundred kB (sparse factors, triplets);
    // with glibc's defaults every patch mapped them afresh and returned them to the
    // system, and page faults took half of a 16×16 flattening (teapot: 4.0 -> 2.1 ms for
    // a 5-iteration patch). A batch process keeps its heap instead. (Blender links
    // jemalloc, which keeps it anyway.)
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    mallopt(M_TOP_PAD, 16 << 20);
#endif
    const Args args = parse(argc, argv);
    if (args.command == "serve")
        return cli::serve(
            [&](const std::vector<std::string>& arguments) {
                std::vector<char*> v = commandLine(argv[0], arguments);
                const int n = static_cast<int>(v.size()) - 1;
                const Args request = parse(n, v.data());
                if (request.command == "serve") {
                    std::cerr << "nurbs-atlas: serve: a request cannot be another server\n";
                    return 2;
                }
                return runArgs(request, n, v.data());
            },
            [&](const std::vector<std::string>& arguments) {
                std::vector<char*> v = commandLine(argv[0], arguments);
                const Args request = parse(static_cast<int>(v.size()) - 1, v.data());
                return containedCommand(request.command, request.positional);
            });
    return runArgs(args, argc, argv);
}

namespace {
int runArgs(const Args& args, int argc, char** argv) {
    return reported([&] {
#ifdef NURBS_ATLAS_HAS_CAD
        // A CAD file is read (and the job run) in a child process: a file that crashes or
        // hangs Open CASCADE ends with a message and exit code 1, never by a signal.
        if (containedCommand(args.command, args.positional)) {
            for (const auto& file : args.positional)
                if (isCadFile(file)) {
                    cli::ContainLimits limits;
                    limits.seconds = doubleOption(args, "timeout", 900.0, 0.0, 1e7);
#if !defined(__SANITIZE_ADDRESS__)
                    // Three quarters of the machine's memory unless told otherwise (not under
                    // AddressSanitizer, whose shadow memory needs the address space).
                    const double ram = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
                    limits.memoryBytes = doubleOption(args, "memory-limit", 0.75 * ram / (1 << 20), 0.0, 1e9) * (1 << 20);
#endif
                    return cli::runContained(file, limits, [&] { return dispatch(args, argc, argv); });
                }
        }
#endif
        return dispatch(args, argc, argv);
    });
}

/// `f()`, or 1 after printing the error it threw.
int reported(const std::function<int()>& f) {
    try {
        return f();
    } catch (const InvalidInput& e) {
        std::cerr << "nurbs-atlas: invalid input:\n" << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "nurbs-atlas: " << e.what() << "\n";
        return 1;
    }
}

int dispatch(const Args& args, int argc, char** argv) {
    return reported([&] {
        if (args.command == "demo") return runDemo(args);
        if (args.command == "flatten") return runFlatten(args);
        if (args.command == "atlas") return runAtlas(args);
        if (args.command == "pattern") return runPattern(args);
        if (args.command == "bench-charts") return runBenchCharts(args);
        if (args.command == "bench-flatten") return runBenchFlatten(args);
        if (args.command == "bench-scale") return runBenchScale(args);
        if (args.command == "bench") return runBench(argc, argv);
#ifdef NURBS_ATLAS_HAS_CAD
        if (args.command == "read-cad") return runReadCad(args);
        if (args.command == "mesh-brep") return runMeshBrep(args);
#endif
        if (args.command.empty() || args.command == "help" || args.options.count("help")) {
            std::cout << kUsage;
            return args.command.empty() ? 2 : 0;
        }
        std::cerr << "nurbs-atlas: unknown command '" << args.command << "'\n" << kUsage;
        return 2;
    });
}
}  // namespace
