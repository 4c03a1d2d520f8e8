#include "nurbs_atlas/pattern.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>

#include "polygon.h"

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

/// Label of the k-th cut seam: A..Z, AA..ZZ, ...
std::string seamLabel(int k) {
    std::string s;
    ++k;
    while (k > 0) {
        const int r = (k - 1) % 26;
        s.insert(s.begin(), static_cast<char>('A' + r));
        k = (k - 1) / 26;
    }
    return s;
}

}  // namespace

std::string sewingPatternSvg(const Model& model, const SeamGraph& g, const std::vector<SeamState>& states,
                             const std::vector<TextureSurface>& textures, const std::vector<int>& patchChart,
                             double atlasScale, const PatternOptions& opt) {
    const int n = static_cast<int>(model.patches.size());
    // Atlas units → mm: atlas / scale = model units, × metres per unit × 1000.
    const double mm = 1000.0 * model.metresPerUnit / std::max(atlasScale, 1e-300);
    auto at = [&](int p, const Eigen::Vector2d& uv) -> Eigen::Vector2d {
        const Eigen::Vector2d t = textures[p].evaluatePoint(uv.x(), uv.y());
        return {t.x() * mm, (1.0 - t.y()) * mm};  // SVG's y grows downwards
    };
    // Which boundary vertices are sewn to a patch of the same piece.
    std::vector<std::vector<std::vector<char>>> sewn(n);
    for (int p = 0; p < n; ++p) {
        sewn[p].resize(g.boundaries[p].loops.size());
        for (std::size_t L = 0; L < g.boundaries[p].loops.size(); ++L)
            sewn[p][L].assign(g.boundaries[p].loops[L].vertices.size(), 0);
    }
    for (std::size_t k = 0; k < g.seams.size(); ++k) {
        if (states[k] != SeamState::Sewn) continue;
        for (int id : g.seams[k].springs) {
            const Spring& sp = g.springs[id];
            sewn[sp.a][sp.loopA][sp.vertexA] = 1;
        }
    }
    const double size = mm + 2 * opt.marginMm;
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(size) << "mm\" height=\"" << fmt(size + 40)
      << "mm\" viewBox=\"" << fmt(-opt.marginMm) << " " << fmt(-opt.marginMm) << " " << fmt(size) << " "
      << fmt(size + 40) << "\">\n";
    s << "<title>" << escapeXml(opt.title) << "</title>\n<g fill=\"none\" stroke-linecap=\"round\">\n";
    // Pieces: per patch, its loop segments: solid where cut, dashed where sewn inside the piece.
    for (int p = 0; p < n; ++p) {
        s << "<g id=\"patch" << p << "\" data-name=\"" << escapeXml(model.patches[p].name) << "\" data-chart=\""
          << patchChart[p] << "\">\n";
        for (std::size_t L = 0; L < g.boundaries[p].loops.size(); ++L) {
            const auto& loop = g.boundaries[p].loops[L];
            const int m = static_cast<int>(loop.vertices.size());
            std::ostringstream cut, inner;
            for (int k = 0; k < m; ++k) {
                const int k1 = (k + 1) % m;
                const bool inside = sewn[p][L][k] && sewn[p][L][k1];
                const Eigen::Vector2d a = at(p, loop.vertices[k].uv), b = at(p, loop.vertices[k1].uv);
                (inside ? inner : cut) << "M" << fmt(a.x()) << " " << fmt(a.y()) << "L" << fmt(b.x()) << " " << fmt(b.y());
            }
            if (!cut.str().empty()) s << "<path stroke=\"black\" stroke-width=\"0.5\" d=\"" << cut.str() << "\"/>\n";
            if (!inner.str().empty())
                s << "<path stroke=\"#666\" stroke-width=\"0.3\" stroke-dasharray=\"2 1.5\" d=\"" << inner.str() << "\"/>\n";
        }
        s << "</g>\n";
    }
    // Cut seams: the same label and the same notches on both sides.
    s << "</g>\n<g font-family=\"sans-serif\" font-size=\"3.5\" text-anchor=\"middle\" fill=\"#b00\">\n";
    int label = 0;
    for (std::size_t k = 0; k < g.seams.size(); ++k) {
        const Seam& sm = g.seams[k];
        if (states[k] == SeamState::Sewn || sm.springs.size() < 2) continue;
        const std::string name = seamLabel(label++);
        // Springs of each side, in boundary order, so both sides get notches at the same points.
        std::vector<int> ids(sm.springs.begin(), sm.springs.end());
        std::vector<int> sideA;
        for (int id : ids)
            if (g.springs[id].a == sm.a) sideA.push_back(id);
        if (sideA.size() < 2) sideA = ids;
        std::sort(sideA.begin(), sideA.end(), [&](int x, int y) {
            const Spring& a = g.springs[x];
            const Spring& b = g.springs[y];
            return a.loopA != b.loopA ? a.loopA < b.loopA : a.vertexA < b.vertexA;
        });
        auto mark = [&](int p, const Eigen::Vector2d& uv, const Eigen::Vector2d& uvNext, bool text) {
            const Eigen::Vector2d x = at(p, uv), y = at(p, uvNext);
            Eigen::Vector2d d = y - x;
            if (d.norm() == 0.0) d = Eigen::Vector2d(1, 0);
            const Eigen::Vector2d nrm = Eigen::Vector2d(-d.y(), d.x()).normalized();
            if (text) {
                const Eigen::Vector2d tp = x - 3.0 * nrm;
                s << "<text x=\"" << fmt(tp.x()) << "\" y=\"" << fmt(tp.y() + 1.2) << "\">" << name << "</text>\n";
            } else {
                const Eigen::Vector2d a = x - 0.5 * opt.notchLength * nrm, b = x + 0.5 * opt.notchLength * nrm;
                s << "<line stroke=\"#b00\" stroke-width=\"0.4\" x1=\"" << fmt(a.x()) << "\" y1=\"" << fmt(a.y())
                  << "\" x2=\"" << fmt(b.x()) << "\" y2=\"" << fmt(b.y()) << "\"/>\n";
            }
        };
        const int m = static_cast<int>(sideA.size());
        for (int f : {m / 4, m / 2, (3 * m) / 4}) {
            const int i = std::clamp(f, 0, m - 2);
            const Spring& sp = g.springs[sideA[i]];
            const Spring& next = g.springs[sideA[i + 1]];
            const bool text = f == m / 2;
            // Side A at its own vertex, side B at the same 3D point.
            mark(sp.a, sp.uvA, next.uvA, text);
            mark(sp.b, sp.uvB, next.uvB, text);
        }
    }
    s << "</g>\n";
    // Legend and a 100 mm scale bar below the drawing.
    const double y0 = mm + 8;
    s << "<g font-family=\"sans-serif\" font-size=\"4\" fill=\"black\">\n";
    s << "<text x=\"0\" y=\"" << fmt(y0) << "\">" << escapeXml(opt.title) << " — true size (mm), "
      << model.patches.size() << " patches, " << (label) << " labelled cut seams</text>\n";
    s << "<text x=\"0\" y=\"" << fmt(y0 + 6) << "\">solid: cut line · dashed: patch border inside a piece · "
         "red labels and notches: sew the edges with the same label together, notch to notch</text>\n";
    s << "<line stroke=\"black\" stroke-width=\"0.6\" x1=\"0\" y1=\"" << fmt(y0 + 12) << "\" x2=\"100\" y2=\""
      << fmt(y0 + 12) << "\"/>\n<text x=\"50\" y=\"" << fmt(y0 + 18) << "\" text-anchor=\"middle\">100 mm</text>\n";
    s << "</g>\n</svg>\n";
    return s.str();
}

std::string sewingPatternSvg(const Model& model, const AtlasResult& atlas, const PatternOptions& options) {
    std::vector<TextureSurface> textures;
    std::vector<int> chart;
    for (const auto& p : atlas.patches) {
        textures.push_back(p.texture);
        chart.push_back(p.chart);
    }
    return sewingPatternSvg(model, atlas.seams, atlas.seamStates, textures, chart, atlas.atlasScale, options);
}

namespace {

std::uint32_t crc32(const unsigned char* d, std::size_t n, std::uint32_t c = 0xffffffffu) {
    static std::uint32_t table[256];
    static bool ready = false;
    if (!ready) {
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t x = i;
            for (int k = 0; k < 8; ++k) x = (x & 1) ? 0xedb88320u ^ (x >> 1) : x >> 1;
            table[i] = x;
        }
        ready = true;
    }
    for (std::size_t i = 0; i < n; ++i) c = table[(c ^ d[i]) & 0xff] ^ (c >> 8);
    return c;
}

void be32(std::string& s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

void chunk(std::string& png, const char* type, const std::string& data) {
    be32(png, static_cast<std::uint32_t>(data.size()));
    std::string body(type, 4);
    body += data;
    png += body;
    be32(png, crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()) ^ 0xffffffffu);
}

}  // namespace

std::string layoutPng(const AtlasResult& atlas, int size) {
    std::vector<TextureSurface> textures;
    std::vector<int> chart;
    for (const auto& p : atlas.patches) {
        textures.push_back(p.texture);
        chart.push_back(p.chart);
    }
    return layoutPng(atlas.seams.boundaries, textures, chart, size);
}

std::string layoutPng(const std::vector<PatchBoundary>& boundaries, const std::vector<TextureSurface>& textures,
                      const std::vector<int>& patchChart, int size) {
    size = std::clamp(size, 16, 8192);
    std::vector<unsigned char> rgb(static_cast<std::size_t>(size) * size * 3, 255);
    auto colour = [](int chart, double shade) {
        const double h = std::fmod(chart * 0.381966, 1.0) * 6.0;
        const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
        double r = 0, g = 0, b = 0;
        if (h < 1) r = 1, g = x; else if (h < 2) r = x, g = 1; else if (h < 3) g = 1, b = x;
        else if (h < 4) g = x, b = 1; else if (h < 5) r = x, b = 1; else r = 1, b = x;
        return std::array<unsigned char, 3>{static_cast<unsigned char>(255 * (0.45 + 0.4 * r) * shade),
                                            static_cast<unsigned char>(255 * (0.45 + 0.4 * g) * shade),
                                            static_cast<unsigned char>(255 * (0.45 + 0.4 * b) * shade)};
    };
    for (std::size_t p = 0; p < textures.size(); ++p) {
        detail::Region2 region;
        for (const auto& loop : boundaries[p].loops) {
            detail::Loop2 l;
            for (const auto& v : loop.vertices) l.push_back(textures[p].evaluatePoint(v.uv.x(), v.uv.y()) * size);
            region.push_back(std::move(l));
        }
        const detail::Box2 b = detail::regionBox(region);
        const auto fill = colour(patchChart[p], 1.0);
        const int y0 = std::max(0, static_cast<int>(b.lo.y())), y1 = std::min(size - 1, static_cast<int>(b.hi.y()) + 1);
        for (int y = y0; y <= y1; ++y) {
            // Scanline crossings of the region (even-odd).
            std::vector<double> xs;
            const double yc = y + 0.5;
            for (const auto& l : region)
                for (std::size_t i = 0, j = l.size() - 1; i < l.size(); j = i++)
                    if ((l[i].y() > yc) != (l[j].y() > yc))
                        xs.push_back(l[i].x() + (yc - l[i].y()) / (l[j].y() - l[i].y()) * (l[j].x() - l[i].x()));
            std::sort(xs.begin(), xs.end());
            for (std::size_t k = 0; k + 1 < xs.size(); k += 2)
                for (int x = std::max(0, static_cast<int>(std::ceil(xs[k] - 0.5)));
                     x <= std::min(size - 1, static_cast<int>(std::floor(xs[k + 1] - 0.5))); ++x) {
                    unsigned char* px = &rgb[(static_cast<std::size_t>(size - 1 - y) * size + x) * 3];
                    px[0] = fill[0];
                    px[1] = fill[1];
                    px[2] = fill[2];
                }
        }
        // Patch border, darker.
        const auto edge = colour(patchChart[p], 0.55);
        for (const auto& l : region)
            for (std::size_t i = 0; i < l.size(); ++i) {
                const Eigen::Vector2d a = l[i], c = l[(i + 1) % l.size()];
                const int steps = std::max(1, static_cast<int>((c - a).norm() * 2));
                for (int k = 0; k <= steps; ++k) {
                    const Eigen::Vector2d q = a + (c - a) * (static_cast<double>(k) / steps);
                    const int x = static_cast<int>(q.x()), y = static_cast<int>(q.y());
                    if (x < 0 || y < 0 || x >= size || y >= size) continue;
                    unsigned char* px = &rgb[(static_cast<std::size_t>(size - 1 - y) * size + x) * 3];
                    px[0] = edge[0];
                    px[1] = edge[1];
                    px[2] = edge[2];
                }
            }
    }
    // PNG: IHDR, one IDAT of stored (uncompressed) deflate blocks, IEND.
    std::string raw;
    raw.reserve(static_cast<std::size_t>(size) * (3 * size + 1));
    for (int y = 0; y < size; ++y) {
        raw.push_back(0);  // filter: none
        raw.append(reinterpret_cast<const char*>(&rgb[static_cast<std::size_t>(y) * size * 3]),
                   static_cast<std::size_t>(size) * 3);
    }
    std::string z;
    z.push_back(0x78);
    z.push_back(0x01);
    std::uint32_t a1 = 1, a2 = 0;
    for (unsigned char c : raw) {
        a1 = (a1 + c) % 65521;
        a2 = (a2 + a1) % 65521;
    }
    for (std::size_t pos = 0; pos < raw.size() || pos == 0;) {
        const std::size_t len = std::min<std::size_t>(65535, raw.size() - pos);
        const bool last = pos + len >= raw.size();
        z.push_back(last ? 1 : 0);
        z.push_back(static_cast<char>(len & 0xff));
        z.push_back(static_cast<char>(len >> 8));
        z.push_back(static_cast<char>(~len & 0xff));
        z.push_back(static_cast<char>((~len >> 8) & 0xff));
        z.append(raw, pos, len);
        pos += len;
        if (last) break;
    }
    be32(z, (a2 << 16) | a1);
    std::string png = "\x89PNG\r\n\x1a\n";
    std::string ihdr;
    be32(ihdr, static_cast<std::uint32_t>(size));
    be32(ihdr, static_cast<std::uint32_t>(size));
    ihdr += std::string("\x08\x02\x00\x00\x00", 5);
    chunk(png, "IHDR", ihdr);
    chunk(png, "IDAT", z);
    chunk(png, "IEND", "");
    return png;
}

}  // namespace nurbs_atlas
