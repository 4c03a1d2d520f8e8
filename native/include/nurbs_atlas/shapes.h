#pragma once
/// \file shapes.h
/// Exact NURBS forms of analytic shapes: circle arcs, surfaces of revolution
/// (cylinder, cone, sphere, torus patches), planes — the fixtures of the tests
/// and the parts of the embedded demo model.

#include "nurbs_atlas/model.h"

namespace nurbs_atlas {

/// A planar rational B-spline profile in the (r, z) half-plane.
struct Profile {
    int order = 2;
    std::vector<double> knots;
    std::vector<Eigen::Vector2d> points;  ///< (r, z)
    std::vector<double> weights;          ///< empty = all 1
};

/// Rational quadratic circle arc from angle a0 to a1 (radians, any sweep up to
/// 2π), split into equal segments of at most 90°; exact.
NurbsCurve2 circleArc(const Eigen::Vector2d& centre, double radius, double a0, double a1);

/// A straight profile from (r0, z0) to (r1, z1).
Profile lineProfile(double r0, double z0, double r1, double z1);

/// The profile of `circleArc` interpreted as (r, z).
Profile arcProfile(const Eigen::Vector2d& centre, double radius, double a0, double a1);

/// Surface of revolution about the z axis: u runs along the arc from angle a0 to
/// a1 (rational quadratic), v along the profile. Exact.
NurbsSurface revolve(const Profile& profile, double a0, double a1);

/// The bilinear patch through four points: S(0,0) = p00, S(1,0) = p10, S(0,1) = p01,
/// S(1,1) = p11 (orders 2, knots {0, 0, 1, 1}).
NurbsSurface bilinearSurface(const Eigen::Vector3d& p00, const Eigen::Vector3d& p10, const Eigen::Vector3d& p01,
                             const Eigen::Vector3d& p11);

/// A flat rectangle [0,w]x[0,h] at z = 0 with a cubic parameterisation that is
/// strongly non-uniform in u and v (developable, not isometric).
NurbsSurface warpedPlane(double width, double height);

/// A closed cylinder (axis z, from z = 0 to `height`) split into `count`
/// rectangular rational patches around the axis, sewn along smooth seams.
Model cylinderPatches(double radius, double height, int count);

/// A CAD-like solid from NURBS patches: a width × depth × height box whose four
/// vertical edges are filleted with `radius`, drilled through by a round hole
/// of `holeRadius` at its centre. Patches: 4 planar sides, 4 quarter-cylinder
/// fillets (smooth seams to the sides), a trimmed top and bottom (rounded
/// rectangle outer loop, circular hole; sharp seams to the sides and fillets)
/// and the hole's wall in 4 quarters. 14 patches; kept sides point out of the solid.
Model filletedBox(double width, double depth, double height, double radius, double holeRadius);

/// The embedded default of the README's main command: a vase of four quarter
/// patches with a flat base, a plate with a circular hole (a trimmed patch), and
/// beside them a filleted, drilled box (filletedBox, 14 patches) — 20 patches
/// with smooth and sharp seams, holes and poles.
Model demoModel();

/// A generated model of exactly `patches` patches for scaling benchmarks: a wavy
/// sheet z = 0.2·sin(x)·cos(0.8·y) over an a × b grid of unit cells (a·b = patches,
/// a the largest divisor <= sqrt(patches)), one bicubic Bezier patch per cell with
/// control points on the height field, so neighbours share their boundary curves
/// exactly; every seventh patch has a round hole (a trimmed patch). Deterministic.
Model wavySheet(int patches);

}  // namespace nurbs_atlas
