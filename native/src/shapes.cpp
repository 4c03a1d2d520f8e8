#include "nurbs_atlas/shapes.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace nurbs_atlas {

NurbsCurve2 circleArc(const Eigen::Vector2d& c, double radius, double a0, double a1) {
    const double sweep = a1 - a0;
    const int segments = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) / (M_PI / 2) - 1e-12)));
    const double step = sweep / segments;
    const double wMid = std::cos(step / 2);
    NurbsCurve2 arc;
    arc.order = 3;
    arc.knots = {0, 0, 0};
    for (int s = 0; s < segments; ++s) {
        const double t0 = a0 + step * s, tm = t0 + step / 2;
        if (s == 0) {
            arc.points.push_back(c + radius * Eigen::Vector2d(std::cos(t0), std::sin(t0)));
            arc.weights.push_back(1.0);
        }
        arc.points.push_back(c + radius / wMid * Eigen::Vector2d(std::cos(tm), std::sin(tm)));
        arc.weights.push_back(wMid);
        const double t1 = t0 + step;
        arc.points.push_back(c + radius * Eigen::Vector2d(std::cos(t1), std::sin(t1)));
        arc.weights.push_back(1.0);
        if (s + 1 < segments) {
            arc.knots.push_back(s + 1);
            arc.knots.push_back(s + 1);
        }
    }
    arc.knots.insert(arc.knots.end(), {double(segments), double(segments), double(segments)});
    return arc;
}

Profile lineProfile(double r0, double z0, double r1, double z1) {
    Profile p;
    p.order = 2;
    p.knots = {0, 0, 1, 1};
    p.points = {{r0, z0}, {r1, z1}};
    return p;
}

Profile arcProfile(const Eigen::Vector2d& centre, double radius, double a0, double a1) {
    const NurbsCurve2 arc = circleArc(centre, radius, a0, a1);
    return Profile{arc.order, arc.knots, arc.points, arc.weights};
}

NurbsSurface revolve(const Profile& profile, double a0, double a1) {
    const NurbsCurve2 arc = circleArc({0, 0}, 1.0, a0, a1);  // unit circle: (cos, sin) control net
    NurbsSurface s;
    s.orderU = arc.order;
    s.orderV = profile.order;
    s.countU = arc.count();
    s.countV = static_cast<int>(profile.points.size());
    s.knotsU = arc.knots;
    s.knotsV = profile.knots;
    s.points.resize(static_cast<std::size_t>(s.countU) * s.countV);
    s.weights.resize(s.points.size());
    for (int j = 0; j < s.countV; ++j)
        for (int i = 0; i < s.countU; ++i) {
            const Eigen::Vector2d rz = profile.points[j];
            const Eigen::Vector2d cs = arc.points[i];
            s.points[j * s.countU + i] = Eigen::Vector3d(rz.x() * cs.x(), rz.x() * cs.y(), rz.y());
            s.weights[j * s.countU + i] = arc.weights[i] * (profile.weights.empty() ? 1.0 : profile.weights[j]);
        }
    return s;
}

NurbsSurface warpedPlane(double width, double height) {
    NurbsSurface s;
    s.orderU = s.orderV = 4;
    s.countU = s.countV = 4;
    s.knotsU = s.knotsV = {0, 0, 0, 0, 1, 1, 1, 1};
    // Control abscissae bunched at one end: x(u) is monotone but far from linear.
    const double xs[4] = {0.0, 0.02, 0.15, 1.0};
    const double ys[4] = {0.0, 0.6, 0.95, 1.0};
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) s.points.push_back({width * xs[i], height * ys[j], 0.0});
    return s;
}

Model demoModel() {
    Model m;
    // Vase: a cubic profile, revolved in four quarters (sewn along smooth seams).
    Profile body;
    body.order = 4;
    body.knots = {0, 0, 0, 0, 0.5, 1, 1, 1, 1};
    body.points = {{0.30, 0.0}, {0.55, 0.25}, {0.20, 0.55}, {0.22, 0.85}, {0.32, 1.0}};
    for (int q = 0; q < 4; ++q) {
        Patch p;
        p.surface = revolve(body, q * M_PI / 2, (q + 1) * M_PI / 2);
        p.name = "vase " + std::to_string(q + 1);
        p.sourceId = q;
        m.patches.push_back(std::move(p));
    }
    // Flat base, meeting the body at a sharp 90°-ish edge.
    Patch base;
    base.surface = revolve(lineProfile(0.0, 0.0, 0.30, 0.0), 0.0, 2 * M_PI);
    base.name = "base";
    base.sourceId = 4;
    m.patches.push_back(std::move(base));
    // A plate with a round hole: a trimmed patch (outer loop = domain border, one hole).
    Patch plate;
    NurbsSurface& s = plate.surface;
    s.orderU = s.orderV = 2;
    s.countU = s.countV = 2;
    s.knotsU = s.knotsV = {0, 0, 1, 1};
    s.points = {{0.6, -0.4, 0.0}, {1.4, -0.4, 0.0}, {0.6, 0.4, 0.0}, {1.4, 0.4, 0.0}};
    TrimLoop outer;
    outer.curves.push_back(NurbsCurve2::polyline({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}}));
    TrimLoop hole;
    hole.outer = false;
    hole.curves.push_back(circleArc({0.5, 0.5}, 0.25, 2 * M_PI, 0.0));  // clockwise: a hole
    plate.trims = {outer, hole};
    plate.name = "plate";
    plate.sourceId = 5;
    m.patches.push_back(std::move(plate));
    // A CAD-like part beside them: the filleted, drilled box (sharp and smooth seams, holes).
    Model box = filletedBox(1.2, 0.8, 0.5, 0.15, 0.15);
    for (Patch& p : box.patches) {
        for (auto& x : p.surface.points) x += Eigen::Vector3d(2.4, 0.0, 0.0);
        p.name = "box " + p.name;
        p.sourceId = static_cast<int>(m.patches.size());
        m.patches.push_back(std::move(p));
    }
    return m;
}

Model cylinderPatches(double radius, double height, int count) {
    Model m;
    for (int k = 0; k < count; ++k) {
        Patch p;
        p.surface = revolve(lineProfile(radius, 0.0, radius, height), 2 * M_PI * k / count, 2 * M_PI * (k + 1) / count);
        p.name = "cylinder " + std::to_string(k + 1);
        p.sourceId = k;
        m.patches.push_back(std::move(p));
    }
    return m;
}

NurbsSurface bilinearSurface(const Eigen::Vector3d& p00, const Eigen::Vector3d& p10, const Eigen::Vector3d& p01,
                             const Eigen::Vector3d& p11) {
    NurbsSurface s;
    s.orderU = s.orderV = 2;
    s.countU = s.countV = 2;
    s.knotsU = s.knotsV = {0, 0, 1, 1};
    s.points = {p00, p10, p01, p11};
    return s;
}

namespace {

NurbsCurve2 segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return NurbsCurve2::polyline({a, b}); }

}  // namespace

Model filletedBox(double W, double D, double H, double r, double rh) {
    Model m;
    const double x = W / 2, y = D / 2, xi = x - r, yi = y - r;
    auto add = [&](NurbsSurface s, const std::string& name, bool reversed) {
        Patch p;
        p.surface = std::move(s);
        p.name = name;
        p.reversed = reversed;
        p.sourceId = static_cast<int>(m.patches.size());
        m.patches.push_back(std::move(p));
    };
    // Sides, each with S_u × S_v pointing out of the box.
    add(bilinearSurface({-xi, -y, 0}, {xi, -y, 0}, {-xi, -y, H}, {xi, -y, H}), "side -y", false);
    add(bilinearSurface({x, -yi, 0}, {x, yi, 0}, {x, -yi, H}, {x, yi, H}), "side +x", false);
    add(bilinearSurface({xi, y, 0}, {-xi, y, 0}, {xi, y, H}, {-xi, y, H}), "side +y", false);
    add(bilinearSurface({-x, yi, 0}, {-x, -yi, 0}, {-x, yi, H}, {-x, -yi, H}), "side -x", false);
    // Fillets: quarter cylinders about the vertical edges (revolve's normal points outwards).
    const Eigen::Vector2d centres[4] = {{xi, -yi}, {xi, yi}, {-xi, yi}, {-xi, -yi}};
    for (int k = 0; k < 4; ++k) {
        NurbsSurface f = revolve(lineProfile(r, 0.0, r, H), -M_PI / 2 + k * M_PI / 2, k * M_PI / 2);
        for (auto& p : f.points) p += Eigen::Vector3d(centres[k].x(), centres[k].y(), 0.0);
        add(std::move(f), "fillet " + std::to_string(k + 1), false);
    }
    // Top and bottom: planes whose (u,v) is (x,y), trimmed to the rounded rectangle with the hole.
    auto cap = [&](double z, bool top) {
        NurbsSurface s;
        s.orderU = s.orderV = 2;
        s.countU = s.countV = 2;
        s.knotsU = {-x, -x, x, x};
        s.knotsV = {-y, -y, y, y};
        s.points = {{-x, -y, z}, {x, -y, z}, {-x, y, z}, {x, y, z}};
        TrimLoop outer;
        outer.curves = {segment({-xi, -y}, {xi, -y}), circleArc({xi, -yi}, r, -M_PI / 2, 0.0),
                        segment({x, -yi}, {x, yi}),   circleArc({xi, yi}, r, 0.0, M_PI / 2),
                        segment({xi, y}, {-xi, y}),   circleArc({-xi, yi}, r, M_PI / 2, M_PI),
                        segment({-x, yi}, {-x, -yi}), circleArc({-xi, -yi}, r, M_PI, 1.5 * M_PI)};
        TrimLoop hole;
        hole.outer = false;
        hole.curves = {circleArc({0.0, 0.0}, rh, 2 * M_PI, 0.0)};
        Patch p;
        p.surface = std::move(s);
        p.trims = {outer, hole};
        p.name = top ? "top" : "bottom";
        p.reversed = !top;  // the bottom's outside is -z, against S_u × S_v
        p.sourceId = static_cast<int>(m.patches.size());
        m.patches.push_back(std::move(p));
    };
    cap(H, true);
    cap(0.0, false);
    // The hole's wall: its outside (out of the solid) faces the axis, against revolve's normal.
    for (int k = 0; k < 4; ++k)
        add(revolve(lineProfile(rh, 0.0, rh, H), k * M_PI / 2, (k + 1) * M_PI / 2), "hole " + std::to_string(k + 1),
            true);
    return m;
}

Model wavySheet(int patches) {
    if (patches < 1) throw std::invalid_argument("wavySheet: expected at least one patch, found " + std::to_string(patches));
    int a = 1;
    for (int d = 1; static_cast<long>(d) * d <= patches; ++d)
        if (patches % d == 0) a = d;
    const int b = patches / a;
    const auto height = [](double x, double y) { return 0.2 * std::sin(x) * std::cos(0.8 * y); };
    Model m;
    m.patches.reserve(static_cast<std::size_t>(patches));
    for (int j = 0; j < a; ++j)
        for (int i = 0; i < b; ++i) {
            Patch p;
            NurbsSurface& s = p.surface;
            s.orderU = s.orderV = 4;
            s.countU = s.countV = 4;
            s.knotsU = s.knotsV = {0, 0, 0, 0, 1, 1, 1, 1};
            for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) {
                    const double x = i + c / 3.0, y = j + r / 3.0;
                    s.points.emplace_back(x, y, height(x, y));
                }
            const int index = static_cast<int>(m.patches.size());
            if (index % 7 == 3) {
                TrimLoop outer;
                outer.curves.push_back(NurbsCurve2::polyline({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}}));
                TrimLoop hole;
                hole.outer = false;
                hole.curves.push_back(circleArc({0.5, 0.5}, 0.2, 2 * M_PI, 0.0));
                p.trims = {outer, hole};
            }
            p.name = "sheet " + std::to_string(i) + "," + std::to_string(j);
            p.sourceId = index;
            m.patches.push_back(std::move(p));
        }
    return m;
}

}  // namespace nurbs_atlas
