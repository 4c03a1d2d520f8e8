// The sewing pattern written out: SVG, DXF (through Debian's dxflib, the reader and
// writer LibreCAD and QCAD use), PNG and JSON; and the atlas layout picture.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include <dxflib/dl_dxf.h>

#include "nurbs_atlas/json.h"
#include "nurbs_atlas/pattern.h"
#include "raster.h"

namespace nurbs_atlas {

namespace {

std::string fmt(double x) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(3);
    s << x;
    return s.str();
}

std::string escapeXml(const std::string& in) {
    std::string out;
    for (char c : in) {
        switch (c) {
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '&': out += "&amp;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

/// Height of a piece's name: as much as fits deep inside it, 2 to 10 mm.
double nameHeight(const PatternPiece& p) { return std::clamp(0.35 * p.labelRoom, 2.0, 10.0); }

/// Where the name goes: beside the grain line, not on it.
Eigen::Vector2d nameAt(const PatternPiece& p) {
    Eigen::Vector2d d = p.grainTo - p.grainFrom;
    if (d.norm() == 0.0) d = Eigen::Vector2d(0, 1);
    d.normalize();
    return p.labelAt + 0.9 * nameHeight(p) * Eigen::Vector2d(d.y(), -d.x());
}

/// The two strokes of an arrowhead at `tip`, pointing away from `from`.
std::array<Eigen::Vector2d, 2> arrowhead(const Eigen::Vector2d& from, const Eigen::Vector2d& tip, double size) {
    Eigen::Vector2d d = tip - from;
    if (d.norm() == 0.0) d = Eigen::Vector2d(0, 1);
    d.normalize();
    const Eigen::Vector2d nrm(-d.y(), d.x());
    return {tip - size * d + 0.5 * size * nrm, tip - size * d - 0.5 * size * nrm};
}

}  // namespace

std::string patternSvg(const Pattern& pat, const PatternOptions& opt) {
    const double M = opt.marginMm, W = pat.width, L = pat.length;
    const double legend = 30.0;
    auto P = [&](const Eigen::Vector2d& q) { return fmt(q.x()) + " " + fmt(L - q.y()); };  // SVG's y grows downwards
    auto path = [&](const std::vector<std::vector<Eigen::Vector2d>>& loops, bool closed) {
        std::string d;
        for (const auto& l : loops) {
            for (std::size_t i = 0; i < l.size(); ++i) d += (i ? "L" : "M") + P(l[i]);
            if (closed && !l.empty()) d += "Z";
        }
        return d;
    };
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(W + 2 * M) << "mm\" height=\""
      << fmt(L + 2 * M + legend) << "mm\" viewBox=\"" << fmt(-M) << " " << fmt(-M) << " " << fmt(W + 2 * M) << " "
      << fmt(L + 2 * M + legend) << "\">\n";
    s << "<title>" << escapeXml(opt.title) << "</title>\n";
    if (pat.nested)
        s << "<rect x=\"0\" y=\"0\" width=\"" << fmt(W) << "\" height=\"" << fmt(L)
          << "\" fill=\"none\" stroke=\"#39c\" stroke-width=\"0.3\" stroke-dasharray=\"6 3\"/>\n";
    // Pieces: cut line solid, sewing line dashed inside an allowance, grain line, name.
    for (const PatternPiece& p : pat.pieces) {
        s << "<g id=\"chart" << p.chart << "\" data-name=\"" << escapeXml(p.name) << "\" data-chart=\"" << p.chart
          << "\" data-patches=\"";
        for (std::size_t i = 0; i < p.patches.size(); ++i) s << (i ? " " : "") << p.patches[i];
        s << "\">\n";
        const detail::Rgb c = detail::chartColour(p.chart, 1.0);
        char fill[8];
        std::snprintf(fill, sizeof fill, "#%02x%02x%02x", c[0], c[1], c[2]);
        s << "<path fill=\"" << fill << "\" fill-opacity=\"0.25\" fill-rule=\"evenodd\" stroke=\"black\" stroke-width=\"0.5\" d=\""
          << path(p.cutLine, true) << "\"/>\n";
        if (pat.seamAllowanceMm > 0.0)
            s << "<path fill=\"none\" stroke=\"black\" stroke-width=\"0.3\" stroke-dasharray=\"3 1.5\" d=\""
              << path(p.sewLine, true) << "\"/>\n";
        const auto a = arrowhead(p.grainFrom, p.grainTo, 3.0), b = arrowhead(p.grainTo, p.grainFrom, 3.0);
        s << "<path fill=\"none\" stroke=\"#06c\" stroke-width=\"0.4\" d=\"M" << P(p.grainFrom) << "L" << P(p.grainTo)
          << "M" << P(a[0]) << "L" << P(p.grainTo) << "L" << P(a[1]) << "M" << P(b[0]) << "L" << P(p.grainFrom) << "L"
          << P(b[1]) << "\"/>\n";
        const Eigen::Vector2d t = nameAt(p);
        s << "<text x=\"" << fmt(t.x()) << "\" y=\"" << fmt(L - t.y()) << "\" font-family=\"sans-serif\" font-size=\""
          << fmt(nameHeight(p)) << "\" text-anchor=\"middle\" dominant-baseline=\"middle\" fill=\"#06c\">"
          << escapeXml(p.name) << "</text>\n";
        s << "</g>\n";
    }
    // Patch borders inside a piece, dashed.
    s << "<g fill=\"none\" stroke=\"#666\" stroke-width=\"0.3\" stroke-dasharray=\"2 1.5\">\n";
    for (const auto& b : pat.sewnBorders) s << "<path d=\"" << path({b.points}, false) << "\"/>\n";
    s << "</g>\n";
    // Cut seams: labels and notches.
    s << "<g font-family=\"sans-serif\" font-size=\"3.5\" text-anchor=\"middle\" dominant-baseline=\"middle\" fill=\"#b00\">\n";
    for (const auto& l : pat.seamLabels)
        s << "<text x=\"" << fmt(l.at.x()) << "\" y=\"" << fmt(L - l.at.y()) << "\">" << escapeXml(l.text) << "</text>\n";
    for (const auto& m : pat.notches)
        s << "<line stroke=\"#b00\" stroke-width=\"0.4\" x1=\"" << fmt(m.a.x()) << "\" y1=\"" << fmt(L - m.a.y())
          << "\" x2=\"" << fmt(m.b.x()) << "\" y2=\"" << fmt(L - m.b.y()) << "\"/>\n";
    s << "</g>\n";
    // Legend and a 100 mm scale bar below the drawing.
    const double y0 = L + 8;
    s << "<g font-family=\"sans-serif\" font-size=\"4\" fill=\"black\">\n";
    s << "<text x=\"0\" y=\"" << fmt(y0) << "\">" << escapeXml(opt.title) << " — true size (mm), " << pat.pieces.size()
      << " pieces, " << pat.cutSeams << " labelled cut seams";
    if (pat.nested)
        s << "; roll " << fmt(W) << " mm wide, " << fmt(L) << " mm used, yield " << std::lround(100 * pat.yield) << " %";
    if (pat.seamAllowanceMm > 0.0) s << "; seam allowance " << fmt(pat.seamAllowanceMm) << " mm";
    s << "</text>\n";
    s << "<text x=\"0\" y=\"" << fmt(y0 + 6) << "\">solid: cut line · dashed: "
      << (pat.seamAllowanceMm > 0.0 ? "sewing line, " : "") << "patch border inside a piece · blue: grain line · "
         "red labels and notches: sew the edges with the same label together, notch to notch</text>\n";
    s << "<line stroke=\"black\" stroke-width=\"0.6\" x1=\"0\" y1=\"" << fmt(y0 + 12) << "\" x2=\"100\" y2=\""
      << fmt(y0 + 12) << "\"/>\n<text x=\"50\" y=\"" << fmt(y0 + 18) << "\" text-anchor=\"middle\">100 mm</text>\n";
    s << "</g>\n</svg>\n";
    return s.str();
}

void writePatternDxf(const Pattern& pat, const std::string& file) {
    DL_Dxf dxf;
    std::unique_ptr<DL_WriterA> dw(dxf.out(file.c_str(), DL_Codes::AC1015));
    if (!dw) throw std::runtime_error("cannot write " + file);
    dxf.writeHeader(*dw);
    dw->dxfString(9, "$INSUNITS");
    dw->dxfInt(70, 4);  // millimetres
    dw->dxfString(9, "$MEASUREMENT");
    dw->dxfInt(70, 1);  // metric
    dw->sectionEnd();
    dw->sectionTables();
    dxf.writeVPort(*dw);
    double dashes[2] = {3.0, -1.5};
    dw->tableLinetypes(4);
    dxf.writeLinetype(*dw, DL_LinetypeData("BYBLOCK", "", 0, 0, 0.0));
    dxf.writeLinetype(*dw, DL_LinetypeData("BYLAYER", "", 0, 0, 0.0));
    dxf.writeLinetype(*dw, DL_LinetypeData("CONTINUOUS", "Solid line", 0, 0, 0.0));
    dxf.writeLinetype(*dw, DL_LinetypeData("DASHED", "Dashed __ __ __", 0, 2, 4.5, dashes));
    dw->tableEnd();
    struct Layer {
        const char* name;
        int colour;
        const char* linetype;
    };
    const Layer layers[] = {{"0", 7, "CONTINUOUS"},      {"CUT", 7, "CONTINUOUS"},    {"SEW", 8, "DASHED"},
                            {"SEWN", 8, "DASHED"},       {"NOTCHES", 1, "CONTINUOUS"}, {"LABELS", 1, "CONTINUOUS"},
                            {"GRAIN", 5, "CONTINUOUS"},  {"NAMES", 5, "CONTINUOUS"}};
    dw->tableLayers(static_cast<int>(std::size(layers)));
    for (const Layer& l : layers)
        dxf.writeLayer(*dw, DL_LayerData(l.name, 0), DL_Attributes("", l.colour, 100, l.linetype, 1.0));
    dw->tableEnd();
    dw->tableStyle(1);
    // "Standard", spelled so: dxflib takes this style's handle for the dimension style's text
    // style only under that name, and otherwise writes an unset value there.
    dxf.writeStyle(*dw, DL_StyleData("Standard", 0, 0.0, 1.0, 0.0, 0, 2.5, "txt", ""));
    dw->tableEnd();
    dxf.writeView(*dw);
    dxf.writeUcs(*dw);
    dw->tableAppid(1);
    dxf.writeAppid(*dw, "ACAD");
    dw->tableEnd();
    dxf.writeDimStyle(*dw, 1, 1, 1, 1, 1);
    dxf.writeBlockRecord(*dw);
    dw->tableEnd();
    dw->sectionEnd();
    dw->sectionBlocks();
    for (const char* b : {"*Model_Space", "*Paper_Space", "*Paper_Space0"}) {
        dxf.writeBlock(*dw, DL_BlockData(b, 0, 0.0, 0.0, 0.0));
        dxf.writeEndBlock(*dw, b);
    }
    dw->sectionEnd();
    dw->sectionEntities();
    auto on = [](const char* layer) { return DL_Attributes(layer, 256, -1, "BYLAYER", 1.0); };
    auto polyline = [&](const std::vector<Eigen::Vector2d>& pts, bool closed, const char* layer) {
        if (pts.size() < 2) return;
        dxf.writePolyline(*dw, DL_PolylineData(static_cast<int>(pts.size()), 0, 0, closed ? 1 : 0), on(layer));
        for (const auto& q : pts) dxf.writeVertex(*dw, DL_VertexData(q.x(), q.y(), 0.0, 0.0));
        dxf.writePolylineEnd(*dw);
    };
    auto line = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const char* layer) {
        dxf.writeLine(*dw, DL_LineData(a.x(), a.y(), 0.0, b.x(), b.y(), 0.0), on(layer));
    };
    auto text = [&](const Eigen::Vector2d& at, double height, const std::string& s, const char* layer) {
        // Centred on `at` (horizontal 1 = centre, vertical 2 = middle: the alignment point counts).
        dxf.writeText(*dw, DL_TextData(at.x(), at.y(), 0.0, at.x(), at.y(), 0.0, height, 1.0, 0, 1, 2, s, "Standard", 0.0),
                      on(layer));
    };
    for (const PatternPiece& p : pat.pieces) {
        for (const auto& l : p.cutLine) polyline(l, true, "CUT");
        if (p.cutLine != p.sewLine)
            for (const auto& l : p.sewLine) polyline(l, true, "SEW");
        line(p.grainFrom, p.grainTo, "GRAIN");
        for (const auto& [from, tip] : {std::pair{p.grainFrom, p.grainTo}, std::pair{p.grainTo, p.grainFrom}})
            for (const auto& q : arrowhead(from, tip, 3.0)) line(q, tip, "GRAIN");
        text(nameAt(p), nameHeight(p), p.name, "NAMES");
    }
    for (const auto& b : pat.sewnBorders) polyline(b.points, false, "SEWN");
    for (const auto& m : pat.notches) line(m.a, m.b, "NOTCHES");
    for (const auto& l : pat.seamLabels) text(l.at, 3.5, l.text, "LABELS");
    dw->sectionEnd();
    dxf.writeObjects(*dw);
    dxf.writeObjectsEnd(*dw);
    dw->dxfEOF();
    dw->close();
    if (!std::ifstream(file)) throw std::runtime_error("cannot write " + file);
}

std::string patternPng(const Pattern& pat, int pixels) {
    pixels = std::clamp(pixels, 16, 8192);
    const double margin = 0.02 * std::max(pat.width, pat.length);
    const double span = pat.width + 2 * margin;
    const double px = pixels / std::max(span, 1e-300);
    const int height = std::clamp(static_cast<int>(std::ceil((pat.length + 2 * margin) * px)), 16, 16384);
    detail::Image img(pixels, height);
    auto P = [&](const Eigen::Vector2d& q) -> Eigen::Vector2d { return (q + Eigen::Vector2d::Constant(margin)) * px; };
    if (pat.nested) {  // the roll's edges
        const Eigen::Vector2d c[4] = {{0, 0}, {pat.width, 0}, {pat.width, pat.length}, {0, pat.length}};
        for (int k = 0; k < 4; ++k) img.line(P(c[k]), P(c[(k + 1) % 4]), {60, 150, 210});
    }
    for (const PatternPiece& p : pat.pieces) {
        detail::Region2 cut;
        for (const auto& l : p.cutLine) {
            detail::Loop2 q;
            for (const auto& v : l) q.push_back(P(v));
            cut.push_back(std::move(q));
        }
        img.fill(cut, detail::chartColour(p.chart, 1.0));
        for (const auto& l : cut)
            for (std::size_t i = 0; i < l.size(); ++i) img.line(l[i], l[(i + 1) % l.size()], {30, 30, 30});
        if (p.sewLine != p.cutLine)  // the sewing line inside the allowance
            for (const auto& l : p.sewLine)
                for (std::size_t i = 0; i < l.size(); ++i)
                    img.line(P(l[i]), P(l[(i + 1) % l.size()]), detail::chartColour(p.chart, 0.6));
        img.line(P(p.grainFrom), P(p.grainTo), {0, 80, 180});
    }
    return img.png();
}

std::string patternJson(const Pattern& pat) {
    JsonWriter w;
    w.beginObject();
    w.field("units", "mm");
    w.field("nested", pat.nested);
    w.field("width", pat.width);
    w.field("length", pat.length);
    w.field("yield", pat.yield);
    w.field("cut_seams", pat.cutSeams);
    w.key("pieces").beginArray();
    for (const PatternPiece& p : pat.pieces) {
        w.beginObject();
        w.field("name", p.name);
        w.field("chart", p.chart);
        w.key("patches").beginArray();
        for (int q : p.patches) w.value(q);
        w.endArray();
        w.field("area", p.area);
        w.field("cut_area", p.cutArea);
        w.field("loops", static_cast<int>(p.cutLine.size()));
        w.field("rotation_degrees", p.rotation * 180.0 / 3.14159265358979323846);
        w.field("grain_turn_degrees", p.grainTurn * 180.0 / 3.14159265358979323846);
        w.endObject();
    }
    w.endArray();
    w.endObject();
    return w.str();
}

std::string sewingPatternSvg(const Model& model, const AtlasResult& atlas, const PatternOptions& options) {
    return patternSvg(buildPattern(model, atlas, options), options);
}

std::string layoutPng(const AtlasResult& atlas, int size, int tile) {
    std::vector<TextureSurface> textures;
    std::vector<int> chart;
    for (const auto& p : atlas.patches) {
        textures.push_back(p.texture);
        chart.push_back(p.chart);
    }
    return layoutPng(atlas.seams.boundaries, textures, chart, size, tile, atlas.extent());
}

std::string layoutPng(const std::vector<PatchBoundary>& boundaries, const std::vector<TextureSurface>& textures,
                      const std::vector<int>& patchChart, int size, int tile, const Eigen::Vector2d& extent) {
    size = std::clamp(size, 16, 8192);
    const Eigen::Vector2d pixels(std::max(1L, std::lround(size * extent.x())), std::max(1L, std::lround(size * extent.y())));
    detail::Image img(static_cast<int>(pixels.x()), static_cast<int>(pixels.y()));
    const Eigen::Vector2d corner(tile % kTilesPerRow, tile / kTilesPerRow);
    for (std::size_t p = 0; p < textures.size(); ++p) {
        detail::Region2 region;
        for (const auto& loop : boundaries[p].loops) {
            detail::Loop2 l;
            for (const auto& v : loop.vertices)
                l.push_back((textures[p].evaluatePoint(v.uv.x(), v.uv.y()) - corner).cwiseProduct(pixels));
            region.push_back(std::move(l));
        }
        img.fill(region, detail::chartColour(patchChart[p], 1.0));
        const detail::Rgb edge = detail::chartColour(patchChart[p], 0.55);
        for (const auto& l : region)
            for (std::size_t i = 0; i < l.size(); ++i) img.line(l[i], l[(i + 1) % l.size()], edge);
    }
    return img.png();
}

std::string layoutSvg(const AtlasResult& atlas) {
    const Eigen::Vector2d px = 1024.0 * atlas.extent();  // per tile
    const int cols = std::min(atlas.tiles, kTilesPerRow), rows = (atlas.tiles + kTilesPerRow - 1) / kTilesPerRow;
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << px.x() * cols << "\" height=\"" << px.y() * rows
      << "\" viewBox=\"0 0 " << px.x() * cols << " " << px.y() * rows << "\">\n";
    for (int t = 0; t < atlas.tiles; ++t)
        s << "<rect x=\"" << px.x() * (t % kTilesPerRow) << "\" y=\"" << px.y() * (rows - 1 - t / kTilesPerRow)
          << "\" width=\"" << px.x() << "\" height=\"" << px.y() << "\" fill=\"white\" stroke=\"black\"/>\n";
    for (std::size_t p = 0; p < atlas.patches.size(); ++p) {
        const int chart = atlas.patches[p].chart;
        const int hue = (chart * 137) % 360;
        for (const auto& loop : atlas.seams.boundaries[p].loops) {
            s << "<polygon fill=\"hsl(" << hue << ",60%,75%)\" fill-opacity=\"0.8\" stroke=\"black\" stroke-width=\"0.5\" points=\"";
            for (const auto& v : loop.vertices) {
                const Eigen::Vector2d t = atlas.patches[p].texture.evaluatePoint(v.uv.x(), v.uv.y());
                s << t.x() * px.x() << "," << (rows - t.y()) * px.y() << " ";
            }
            s << "\"/>\n";
        }
    }
    s << "</svg>\n";
    return s.str();
}

}  // namespace nurbs_atlas
