#include "nurbs_atlas/tessellate.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace nurbs_atlas {

std::vector<double> gridParameters(const std::vector<double>& knots, int order, int count, int samplesPerSpan) {
    const int per = std::max(samplesPerSpan, 1);
    std::vector<double> distinct;
    for (int i = order - 1; i <= count; ++i)
        if (distinct.empty() || knots[i] > distinct.back()) distinct.push_back(knots[i]);
    std::vector<double> t;
    for (std::size_t a = 0; a + 1 < distinct.size(); ++a)
        for (int i = 0; i < per; ++i) t.push_back(distinct[a] + (distinct[a + 1] - distinct[a]) * i / per);
    t.push_back(distinct.back());
    return t;
}

namespace {

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Moves every vertex of the patch's kept triangles that lies outside the trim
/// onto the nearest point of the trim polygons, so that the mesh ends at the trim
/// instead of overhanging it; triangles that snapping collapses or turns over are dropped.
void snapToTrim(const Patch& patch, const std::vector<std::vector<Eigen::Vector2d>>& polys, int base,
                Tessellation& out) {
    const std::size_t first = std::find_if(out.trianglePatch.begin(), out.trianglePatch.end(),
                                           [&](int p) { return p == out.vertexPatch[base]; }) -
                              out.trianglePatch.begin();
    std::vector<char> used(out.positions.size() - base, 0);
    for (std::size_t t = first; t < out.triangles.size(); ++t)
        for (int v : out.triangles[t]) used[v - base] = 1;
    for (std::size_t k = 0; k < used.size(); ++k) {
        if (!used[k]) continue;
        Eigen::Vector2d& uv = out.parameters[base + k];
        if (insideTrim(polys, uv)) continue;
        double best = 1e300;
        Eigen::Vector2d nearest = uv;
        for (const auto& poly : polys)
            for (std::size_t i = 0; i < poly.size(); ++i) {
                const Eigen::Vector2d a = poly[i], d = poly[(i + 1) % poly.size()] - a;
                const double dd = d.squaredNorm();
                const double t = dd > 0.0 ? std::clamp((uv - a).dot(d) / dd, 0.0, 1.0) : 0.0;
                const Eigen::Vector2d q = a + t * d;
                if ((q - uv).squaredNorm() < best) {
                    best = (q - uv).squaredNorm();
                    nearest = q;
                }
            }
        uv = nearest;
        out.positions[base + k] = patch.surface.evaluatePoint(uv.x(), uv.y());
    }
    // Drop triangles that snapping collapsed or turned over in (u,v).
    std::size_t keep = first;
    for (std::size_t t = first; t < out.triangles.size(); ++t) {
        const auto& T = out.triangles[t];
        const auto& a = out.parameters[T[0]];
        const double area = cross2(out.parameters[T[1]] - a, out.parameters[T[2]] - a);
        if (!(area > 0.0)) continue;
        out.triangles[keep] = T;
        out.trianglePatch[keep] = out.trianglePatch[t];
        ++keep;
    }
    out.triangles.resize(keep);
    out.trianglePatch.resize(keep);
}

}  // namespace

namespace {

/// The grid tessellation with each patch's parameters per direction from `params`.
template <class Params>
Tessellation gridTessellation(const Model& model, const Params& params) {
    Tessellation out;
    for (std::size_t pi = 0; pi < model.patches.size(); ++pi) {
        const Patch& patch = model.patches[pi];
        const NurbsSurface& s = patch.surface;
        const auto us = params(static_cast<int>(pi), s, true);
        const auto vs = params(static_cast<int>(pi), s, false);
        const auto polys = trimPolygons(patch, 32);
        const int nu = static_cast<int>(us.size()), nv = static_cast<int>(vs.size());
        const int base = static_cast<int>(out.positions.size());
        for (int j = 0; j < nv; ++j)
            for (int i = 0; i < nu; ++i) {
                out.positions.push_back(s.evaluatePoint(us[i], vs[j]));
                out.parameters.emplace_back(us[i], vs[j]);
                out.vertexPatch.push_back(static_cast<int>(pi));
            }
        auto id = [&](int i, int j) { return base + j * nu + i; };
        for (int j = 0; j + 1 < nv; ++j)
            for (int i = 0; i + 1 < nu; ++i) {
                const std::array<int, 3> tris[2] = {{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                                                    {id(i, j), id(i + 1, j + 1), id(i, j + 1)}};
                for (const auto& t : tris) {
                    if (!polys.empty()) {
                        const Eigen::Vector2d c = (out.parameters[t[0]] + out.parameters[t[1]] +
                                                   out.parameters[t[2]]) / 3.0;
                        if (!insideTrim(polys, c)) continue;
                    }
                    out.triangles.push_back(t);
                    out.trianglePatch.push_back(static_cast<int>(pi));
                }
            }
        if (!polys.empty()) snapToTrim(patch, polys, base, out);
    }
    // Drop vertices no triangle uses (trimmed away), keeping order.
    std::vector<int> remap(out.positions.size(), -1);
    for (const auto& t : out.triangles)
        for (int v : t) remap[v] = 0;
    int next = 0;
    Tessellation kept;
    for (std::size_t v = 0; v < remap.size(); ++v) {
        if (remap[v] < 0) continue;
        remap[v] = next++;
        kept.positions.push_back(out.positions[v]);
        kept.parameters.push_back(out.parameters[v]);
        kept.vertexPatch.push_back(out.vertexPatch[v]);
    }
    for (auto t : out.triangles) {
        for (int& v : t) v = remap[v];
        kept.triangles.push_back(t);
    }
    kept.trianglePatch = std::move(out.trianglePatch);
    dropCollapsed(kept);
    return kept;
}

}  // namespace

Tessellation tessellateGrid(const Model& model, int samplesPerSpan) {
    return gridTessellation(model, [&](int, const NurbsSurface& s, bool u) {
        return u ? gridParameters(s.knotsU, s.orderU, s.countU, samplesPerSpan)
                 : gridParameters(s.knotsV, s.orderV, s.countV, samplesPerSpan);
    });
}

Tessellation tessellateUniform(const Model& model, int segments) {
    return tessellateUniform(model, std::vector<int>(model.patches.size(), segments));
}

Tessellation tessellateUniform(const Model& model, const std::vector<int>& segments) {
    if (segments.size() != model.patches.size())
        throw InvalidInput({Problem{-1, {}, "segments", "one count per patch (" + std::to_string(model.patches.size()) + ")",
                                    std::to_string(segments.size())}});
    return gridTessellation(model, [&](int patch, const NurbsSurface& s, bool u) {
        const int n = std::max(segments[patch], 1);
        const auto d = u ? s.domainU() : s.domainV();
        std::vector<double> t(n + 1);
        for (int i = 0; i <= n; ++i) t[i] = i == n ? d[1] : d[0] + (d[1] - d[0]) * i / n;
        return t;
    });
}

std::string toObj(const Tessellation& t, const Model& model, const std::vector<Eigen::Vector2d>* uvs) {
    std::ostringstream o;
    o.precision(9);
    o << "# NURBS Atlas tessellation: " << model.patches.size() << " patches, " << t.positions.size()
      << " vertices, " << t.triangles.size() << " triangles\n";
    for (const auto& p : t.positions) o << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
    const auto& tex = uvs ? *uvs : t.parameters;
    for (const auto& q : tex) o << "vt " << q.x() << ' ' << q.y() << '\n';
    int current = -1;
    for (std::size_t k = 0; k < t.triangles.size(); ++k) {
        if (t.trianglePatch[k] != current) {
            current = t.trianglePatch[k];
            const std::string& name = model.patches[current].name;
            o << "g patch_" << current;
            if (!name.empty()) {
                std::string clean = name;
                std::replace_if(clean.begin(), clean.end(), [](char c) { return c == ' ' || c == '\t'; }, '_');
                o << '_' << clean;
            }
            o << '\n';
        }
        const auto& f = t.triangles[k];
        o << "f";
        for (int v : f) o << ' ' << v + 1 << '/' << v + 1;
        o << '\n';
    }
    return o.str();
}

}  // namespace nurbs_atlas
