#include "nurbs_atlas/nurbs.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "format.h"

namespace nurbs_atlas {

using detail::num;

namespace {

void add(std::vector<Problem>& problems, const std::string& field, std::string expected,
         std::string found) {
    problems.push_back(Problem{-1, {}, field, std::move(expected), std::move(found)});
}

bool allFinite(const double* x, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
        if (!std::isfinite(x[i])) return false;
    return true;
}

}  // namespace

std::string Problem::message() const {
    std::ostringstream s;
    if (patch >= 0) {
        s << "patch " << patch;
        if (!patchName.empty()) s << " '" << patchName << "'";
        s << ": ";
    } else if (!patchName.empty()) {
        s << "'" << patchName << "': ";
    }
    s << field << ": expected " << expected << ", found " << found;
    return s.str();
}

static std::string joinMessages(const std::vector<Problem>& problems) {
    std::string out;
    for (const auto& p : problems) {
        if (!out.empty()) out += '\n';
        out += p.message();
    }
    return out.empty() ? std::string("invalid input") : out;
}

InvalidInput::InvalidInput(std::vector<Problem> problems)
    : std::invalid_argument(joinMessages(problems)), problems_(std::move(problems)) {}

// ---------------------------------------------------------------------------
// Basis functions (Piegl & Tiller, The NURBS Book, A2.1 and A2.3)

int findSpan(const std::vector<double>& knots, int order, int count, double t) {
    const int p = order - 1;
    if (t >= knots[count]) {
        int s = count - 1;
        while (s > p && knots[s] >= knots[count]) --s;
        return s;
    }
    if (t <= knots[p]) t = knots[p];
    auto first = knots.begin() + p, last = knots.begin() + count;
    int s = static_cast<int>(std::upper_bound(first, last, t) - knots.begin()) - 1;
    return std::clamp(s, p, count - 1);
}

void evaluateBasis(const std::vector<double>& knots, int order, int count, double t,
                   int derivatives, BasisValues& out) {
    const int p = order - 1;
    t = std::clamp(t, knots[p], knots[count]);
    const int s = findSpan(knots, order, count, t);
    out.span = s;
    const int nd = std::min(derivatives, p);

    double ndu[kMaxOrder][kMaxOrder];
    double left[kMaxOrder], right[kMaxOrder];
    ndu[0][0] = 1.0;
    for (int j = 1; j <= p; ++j) {
        left[j] = t - knots[s + 1 - j];
        right[j] = knots[s + j] - t;
        double saved = 0.0;
        for (int r = 0; r < j; ++r) {
            ndu[j][r] = right[r + 1] + left[j - r];  // knot difference, > 0 on a non-empty span
            const double temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    for (int j = 0; j <= p; ++j) out.values[0][j] = ndu[j][p];
    for (int k = 1; k <= 2; ++k)
        for (int j = 0; j <= p; ++j) out.values[k][j] = 0.0;

    double a[2][kMaxOrder];
    for (int r = 0; r <= p; ++r) {
        int s1 = 0, s2 = 1;
        a[0][0] = 1.0;
        for (int k = 1; k <= nd; ++k) {
            double d = 0.0;
            const int rk = r - k, pk = p - k;
            if (r >= k) {
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                d = a[s2][0] * ndu[rk][pk];
            }
            const int j1 = rk >= -1 ? 1 : -rk;
            const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
            for (int j = j1; j <= j2; ++j) {
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
                d += a[s2][j] * ndu[rk + j][pk];
            }
            if (r <= pk) {
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                d += a[s2][k] * ndu[r][pk];
            }
            out.values[k][r] = d;
            std::swap(s1, s2);
        }
    }
    double factor = p;
    for (int k = 1; k <= nd; ++k) {
        for (int j = 0; j <= p; ++j) out.values[k][j] *= factor;
        factor *= (p - k);
    }
}

void checkKnots(const std::vector<double>& knots, int order, int count, const std::string& field,
                std::vector<Problem>& problems) {
    const std::size_t want = static_cast<std::size_t>(count) + order;
    if (knots.size() != want) {
        add(problems, field,
            num(static_cast<double>(want)) + " knots (count " + std::to_string(count) + " + order " +
                std::to_string(order) + ")",
            std::to_string(knots.size()));
        return;
    }
    for (std::size_t i = 0; i < knots.size(); ++i) {
        if (!std::isfinite(knots[i])) {
            add(problems, field + "[" + std::to_string(i) + "]", "a finite knot", num(knots[i]));
            return;
        }
    }
    for (std::size_t i = 1; i < knots.size(); ++i) {
        if (knots[i] < knots[i - 1]) {
            add(problems, field + "[" + std::to_string(i) + "]",
                "non-decreasing knots (>= " + num(knots[i - 1]) + ")", num(knots[i]));
            return;
        }
    }
    if (!(knots[order - 1] < knots[count]))
        add(problems, field, "a non-empty domain knots[order-1] < knots[count]",
            "[" + num(knots[order - 1]) + ", " + num(knots[count]) + "]");
}

// ---------------------------------------------------------------------------
// Surfaces

template <int Dim>
bool NurbsSurfaceT<Dim>::isRational() const {
    if (weights.empty()) return false;
    for (double w : weights)
        if (w != weights.front()) return true;
    return false;
}

template <int Dim>
SurfacePointT<Dim> NurbsSurfaceT<Dim>::evaluate(double u, double v, int derivatives) const {
    using V = Vec;
    BasisValues bu, bv;
    evaluateBasis(knotsU, orderU, countU, u, derivatives, bu);
    evaluateBasis(knotsV, orderV, countV, v, derivatives, bv);
    // Homogeneous sums A = Σ N N w P and W = Σ N N w with their derivatives.
    V A[3][3];
    double W[3][3];
    for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) {
            A[k][l] = V::Zero();
            W[k][l] = 0.0;
        }
    const int iu0 = bu.span - orderU + 1, iv0 = bv.span - orderV + 1;
    const int nd = std::clamp(derivatives, 0, 2);
    for (int b = 0; b < orderV; ++b) {
        const int j = iv0 + b;
        for (int a = 0; a < orderU; ++a) {
            const int i = iu0 + a;
            const double w = weight(i, j);
            const V wp = w * point(i, j);
            for (int k = 0; k <= nd; ++k) {
                const double nu = bu.values[k][a];
                if (nu == 0.0) continue;
                for (int l = 0; k + l <= nd; ++l) {
                    const double n = nu * bv.values[l][b];
                    A[k][l] += n * wp;
                    W[k][l] += n * w;
                }
            }
        }
    }
    SurfacePointT<Dim> r;
    const double iw = 1.0 / W[0][0];
    r.p = A[0][0] * iw;
    if (nd >= 1) {
        r.du = (A[1][0] - W[1][0] * r.p) * iw;
        r.dv = (A[0][1] - W[0][1] * r.p) * iw;
    }
    if (nd >= 2) {
        r.duu = (A[2][0] - 2.0 * W[1][0] * r.du - W[2][0] * r.p) * iw;
        r.duv = (A[1][1] - W[1][0] * r.dv - W[0][1] * r.du - W[1][1] * r.p) * iw;
        r.dvv = (A[0][2] - 2.0 * W[0][1] * r.dv - W[0][2] * r.p) * iw;
    }
    return r;
}

template <int Dim>
void NurbsSurfaceT<Dim>::check(const std::string& prefix, std::vector<Problem>& problems) const {
    const std::size_t before = problems.size();
    auto orderOk = [&](int order, const char* name) {
        if (order < 2 || order > kMaxOrder) {
            add(problems, prefix + "." + name,
                "an order from 2 to " + std::to_string(kMaxOrder), std::to_string(order));
            return false;
        }
        return true;
    };
    const bool ou = orderOk(orderU, "orderU"), ov = orderOk(orderV, "orderV");
    if (ou && countU < orderU)
        add(problems, prefix + ".countU", "at least orderU = " + std::to_string(orderU) + " control points",
            std::to_string(countU));
    if (ov && countV < orderV)
        add(problems, prefix + ".countV", "at least orderV = " + std::to_string(orderV) + " control points",
            std::to_string(countV));
    if (problems.size() != before) return;
    checkKnots(knotsU, orderU, countU, prefix + ".knotsU", problems);
    checkKnots(knotsV, orderV, countV, prefix + ".knotsV", problems);
    const std::size_t n = static_cast<std::size_t>(countU) * countV;
    if (points.size() != n) {
        add(problems, prefix + ".points", std::to_string(n) + " control points (countU " +
                                              std::to_string(countU) + " x countV " +
                                              std::to_string(countV) + ")",
            std::to_string(points.size()));
        return;
    }
    for (std::size_t k = 0; k < n; ++k) {
        if (!allFinite(points[k].data(), Dim)) {
            std::ostringstream f;
            f << points[k].transpose();
            add(problems,
                prefix + ".points[" + std::to_string(k) + "] (i=" + std::to_string(k % countU) +
                    ", j=" + std::to_string(k / countU) + ")",
                "finite coordinates", f.str());
            break;
        }
    }
    if (!weights.empty() && weights.size() != n) {
        add(problems, prefix + ".weights", std::to_string(n) + " weights or none",
            std::to_string(weights.size()));
        return;
    }
    for (std::size_t k = 0; k < weights.size(); ++k) {
        if (!(weights[k] > 0.0) || !std::isfinite(weights[k])) {
            add(problems,
                prefix + ".weights[" + std::to_string(k) + "] (i=" + std::to_string(k % countU) +
                    ", j=" + std::to_string(k / countU) + ")",
                "a finite weight > 0", num(weights[k]));
            break;
        }
    }
}

template <int Dim>
void NurbsSurfaceT<Dim>::validate() const {
    std::vector<Problem> problems;
    check("surface", problems);
    if (!problems.empty()) throw InvalidInput(std::move(problems));
}

template <int Dim>
void insertKnot(NurbsSurfaceT<Dim>& s, bool alongU, double t) {
    using H = Eigen::Matrix<double, Dim + 1, 1>;
    std::vector<double>& U = alongU ? s.knotsU : s.knotsV;
    const int order = alongU ? s.orderU : s.orderV;
    const int count = alongU ? s.countU : s.countV;
    const int other = alongU ? s.countV : s.countU;
    const int p = order - 1;
    const int k = findSpan(U, order, count, t);
    const int newU = alongU ? s.countU + 1 : s.countU, newV = alongU ? s.countV : s.countV + 1;
    std::vector<typename NurbsSurfaceT<Dim>::Vec> pts(static_cast<std::size_t>(newU) * newV);
    std::vector<double> ws(pts.size());
    auto at = [&](int along, int across) { return alongU ? across * s.countU + along : along * s.countU + across; };
    auto atNew = [&](int along, int across) { return alongU ? across * newU + along : along * newU + across; };
    for (int c = 0; c < other; ++c) {
        auto hom = [&](int i) {
            const int id = at(i, c);
            const double w = s.weights.empty() ? 1.0 : s.weights[id];
            H h;
            h.template head<Dim>() = w * s.points[id];
            h[Dim] = w;
            return h;
        };
        for (int i = 0; i <= count; ++i) {
            H q;
            if (i <= k - p) {
                q = hom(i);
            } else if (i > k) {
                q = hom(i - 1);
            } else {
                const double a = (t - U[i]) / (U[i + p] - U[i]);
                q = a * hom(i) + (1.0 - a) * hom(i - 1);
            }
            const int id = atNew(i, c);
            ws[id] = q[Dim];
            pts[id] = q.template head<Dim>() / q[Dim];
        }
    }
    U.insert(U.begin() + k + 1, t);
    s.countU = newU;
    s.countV = newV;
    s.points = std::move(pts);
    const bool rational = !s.weights.empty();
    s.weights = rational ? std::move(ws) : std::vector<double>();
}

template void insertKnot<2>(NurbsSurfaceT<2>&, bool, double);
template void insertKnot<3>(NurbsSurfaceT<3>&, bool, double);

template struct NurbsSurfaceT<2>;
template struct NurbsSurfaceT<3>;

Eigen::Vector3d surfaceNormal(const SurfacePoint& s) {
    Eigen::Vector3d n = s.du.cross(s.dv);
    const double len = n.norm();
    return len > 0.0 && std::isfinite(len) ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

void evaluateBatch(const NurbsSurface& s, const double* uv, std::size_t n, double* points,
                   double* du, double* dv, double* duu, double* duv, double* dvv, double* normals) {
    const int nd = (duu || duv || dvv) ? 2 : ((du || dv || normals) ? 1 : 0);
    auto put = [](double* out, std::size_t k, const Eigen::Vector3d& x) {
        if (out) {
            out[3 * k] = x.x();
            out[3 * k + 1] = x.y();
            out[3 * k + 2] = x.z();
        }
    };
    for (std::size_t k = 0; k < n; ++k) {
        const SurfacePoint e = s.evaluate(uv[2 * k], uv[2 * k + 1], nd);
        put(points, k, e.p);
        put(du, k, e.du);
        put(dv, k, e.dv);
        put(duu, k, e.duu);
        put(duv, k, e.duv);
        put(dvv, k, e.dvv);
        if (normals) put(normals, k, surfaceNormal(e));
    }
}

// ---------------------------------------------------------------------------
// Curves

std::array<Eigen::Vector2d, 2> NurbsCurve2::evaluate(double t) const {
    BasisValues b;
    evaluateBasis(knots, order, count(), t, 1, b);
    Eigen::Vector2d A = Eigen::Vector2d::Zero(), Ad = Eigen::Vector2d::Zero();
    double W = 0.0, Wd = 0.0;
    const int i0 = b.span - order + 1;
    for (int a = 0; a < order; ++a) {
        const int i = i0 + a;
        const double w = weights.empty() ? 1.0 : weights[i];
        A += b.values[0][a] * w * points[i];
        Ad += b.values[1][a] * w * points[i];
        W += b.values[0][a] * w;
        Wd += b.values[1][a] * w;
    }
    const Eigen::Vector2d p = A / W;
    return {p, (Ad - Wd * p) / W};
}

void NurbsCurve2::check(const std::string& prefix, std::vector<Problem>& problems) const {
    if (order < 2 || order > kMaxOrder) {
        add(problems, prefix + ".order", "an order from 2 to " + std::to_string(kMaxOrder),
            std::to_string(order));
        return;
    }
    if (count() < order) {
        add(problems, prefix + ".points", "at least order = " + std::to_string(order) + " points",
            std::to_string(count()));
        return;
    }
    checkKnots(knots, order, count(), prefix + ".knots", problems);
    for (int i = 0; i < count(); ++i)
        if (!allFinite(points[i].data(), 2)) {
            add(problems, prefix + ".points[" + std::to_string(i) + "]", "finite coordinates",
                num(points[i].x()) + " " + num(points[i].y()));
            break;
        }
    if (!weights.empty() && static_cast<int>(weights.size()) != count()) {
        add(problems, prefix + ".weights", std::to_string(count()) + " weights or none",
            std::to_string(weights.size()));
        return;
    }
    for (std::size_t i = 0; i < weights.size(); ++i)
        if (!(weights[i] > 0.0) || !std::isfinite(weights[i])) {
            add(problems, prefix + ".weights[" + std::to_string(i) + "]", "a finite weight > 0",
                num(weights[i]));
            break;
        }
}

NurbsCurve2 NurbsCurve2::polyline(const std::vector<Eigen::Vector2d>& pts) {
    NurbsCurve2 c;
    c.order = 2;
    c.points = pts;
    c.knots.assign(pts.size() + 2, 0.0);
    double t = 0.0;
    for (std::size_t i = 1; i < pts.size(); ++i) {
        t += (pts[i] - pts[i - 1]).norm();
        c.knots[i + 1] = t;
    }
    if (pts.size() >= 2) c.knots[pts.size() + 1] = t;
    return c;
}

}  // namespace nurbs_atlas
