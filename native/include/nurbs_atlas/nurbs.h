#pragma once
/// \file nurbs.h
/// Rational B-spline (NURBS) surfaces and 2D curves: evaluation with first and
/// second derivatives. Blender's knot rule and its splines: io_blender.h.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

#include "nurbs_atlas/errors.h"

namespace nurbs_atlas {

/// Highest supported order (degree + 1) in each direction. Fixed so that basis
/// evaluation needs no allocation; CAD data seen so far stays below 12.
constexpr int kMaxOrder = 16;

/// The non-zero B-spline basis functions of one direction at one parameter and
/// their derivatives: `values[k][i]` is the k-th derivative of
/// N_{span-order+1+i}(t), i = 0..order-1.
struct BasisValues {
    int span = 0;  ///< knot span index s with knots[s] <= t < knots[s+1]
    std::array<std::array<double, kMaxOrder>, 3> values{};
};

/// Knot span containing t for `count` control points of `order`. t is clamped to
/// the domain [knots[order-1], knots[count]]; at the domain end the last
/// non-empty span is used, so the end point is exact.
int findSpan(const std::vector<double>& knots, int order, int count, double t);

/// Basis functions and up to `derivatives` (0..2) derivatives at t (Cox–de Boor,
/// 0/0 := 0 through the span choice).
void evaluateBasis(const std::vector<double>& knots, int order, int count, double t,
                   int derivatives, BasisValues& out);

/// Checks one knot vector; appends problems naming `field`.
void checkKnots(const std::vector<double>& knots, int order, int count, const std::string& field,
                std::vector<Problem>& problems);

/// Position and partial derivatives of a surface at one (u,v).
template <int Dim>
struct SurfacePointT {
    using Vec = Eigen::Matrix<double, Dim, 1>;
    Vec p = Vec::Zero(), du = Vec::Zero(), dv = Vec::Zero();
    Vec duu = Vec::Zero(), duv = Vec::Zero(), dvv = Vec::Zero();
};

/// A rational tensor-product B-spline surface with control points in R^Dim.
/// Control point (i, j) — i along u, j along v — is `points[j * countU + i]`
/// (u fastest, as Blender stores them). Empty `weights` means all 1.
/// Dim = 3 is a geometric patch; Dim = 2 is a texture NURBS (same knots, orders
/// and weights as its patch, 2D atlas control points).
template <int Dim>
struct NurbsSurfaceT {
    using Vec = Eigen::Matrix<double, Dim, 1>;
    int orderU = 4, orderV = 4;
    int countU = 0, countV = 0;
    std::vector<double> knotsU, knotsV;  ///< sizes countU + orderU, countV + orderV
    std::vector<Vec> points;             ///< countU * countV
    std::vector<double> weights;         ///< countU * countV, or empty for a polynomial surface

    double weight(int i, int j) const { return weights.empty() ? 1.0 : weights[j * countU + i]; }
    const Vec& point(int i, int j) const { return points[j * countU + i]; }
    bool isRational() const;

    /// Parameter domain [knots[order-1], knots[count]] in u and v.
    std::array<double, 2> domainU() const { return {knotsU[orderU - 1], knotsU[countU]}; }
    std::array<double, 2> domainV() const { return {knotsV[orderV - 1], knotsV[countV]}; }

    /// Point and derivatives up to `derivatives` (0, 1 or 2) at (u,v), exact
    /// rational derivatives by the quotient rule. Precondition: valid().
    SurfacePointT<Dim> evaluate(double u, double v, int derivatives = 1) const;
    Vec evaluatePoint(double u, double v) const { return evaluate(u, v, 0).p; }

    /// Every structural problem: orders, counts, knots, non-finite values, weights.
    /// `prefix` starts each field name (e.g. "surface").
    void check(const std::string& prefix, std::vector<Problem>& problems) const;
    /// Throws InvalidInput when check() finds anything.
    void validate() const;
};

/// Inserts knot t once into one direction (Boehm, in homogeneous coordinates):
/// the surface is exactly the same function afterwards, with one more control
/// point row/column. t must lie inside the domain.
template <int Dim>
void insertKnot(NurbsSurfaceT<Dim>& s, bool alongU, double t);

using NurbsSurface = NurbsSurfaceT<3>;
using TextureSurface = NurbsSurfaceT<2>;
using SurfacePoint = SurfacePointT<3>;

/// Unit normal S_u × S_v / |S_u × S_v|; zero where the surface is degenerate.
Eigen::Vector3d surfaceNormal(const SurfacePoint& s);

/// Batch evaluation over n (u,v) pairs (row-major n×2). Each output is an n×3
/// row-major array; pass nullptr for what you do not need. Derivatives only as
/// far as requested.
void evaluateBatch(const NurbsSurface& s, const double* uv, std::size_t n, double* points,
                   double* du = nullptr, double* dv = nullptr, double* duu = nullptr,
                   double* duv = nullptr, double* dvv = nullptr, double* normals = nullptr);

/// A rational B-spline curve in the plane — a trimming curve in a patch's
/// parameter domain.
struct NurbsCurve2 {
    int order = 2;
    std::vector<double> knots;              ///< points.size() + order
    std::vector<Eigen::Vector2d> points;
    std::vector<double> weights;            ///< empty = all 1

    int count() const { return static_cast<int>(points.size()); }
    std::array<double, 2> domain() const { return {knots[order - 1], knots[count()]}; }
    /// Point and first derivative at t. Precondition: check() found nothing.
    std::array<Eigen::Vector2d, 2> evaluate(double t) const;
    Eigen::Vector2d evaluatePoint(double t) const { return evaluate(t)[0]; }
    void check(const std::string& prefix, std::vector<Problem>& problems) const;

    /// A polyline (order 2) through the given points with chord-length knots.
    static NurbsCurve2 polyline(const std::vector<Eigen::Vector2d>& pts);
};

}  // namespace nurbs_atlas
