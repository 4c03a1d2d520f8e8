#pragma once
/// \file io_blender.h
/// Blender's NURBS as its Python API gives them: Blender 3.4.1's knot rule
/// (`calcknots`, ../shared/BLENDER_FACTS.md), its validity rule, the conversion of a
/// spline to the open surface that evaluates as Blender does, and where Blender's
/// own tessellation samples it.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "nurbs_atlas/nurbs.h"

namespace nurbs_atlas {

/// Blender 3.4.1's knot vector for a spline direction (`calcknots`), including
/// the extra knots of a cyclic direction. Size count + order (+ order-1 cyclic).
std::vector<double> blenderKnotVector(int count, int order, bool cyclic, bool endpoint, bool bezier);

/// Blender's own validity rule for one direction; empty when valid, else the reason.
std::string blenderDirectionProblem(int count, int order, bool cyclic, bool endpoint, bool bezier);

/// One Blender NURBS spline as Python reads it: `points` are (x, y, z, w) with
/// Euclidean xyz and weight w, u fastest (`points[j*countU + i]`).
struct BlenderSpline {
    int countU = 0, countV = 0;
    int orderU = 4, orderV = 4;
    bool cyclicU = false, cyclicV = false;
    bool endpointU = false, endpointV = false;
    bool bezierU = false, bezierV = false;
    std::vector<Eigen::Vector4d> points;
};

/// The open (non-periodic) surface that evaluates exactly as Blender evaluates
/// the spline over its domain: a cyclic direction gets its first order-1 control
/// points repeated at the end. Throws InvalidInput (field names prefixed by
/// `name`) for a spline Blender itself calls invalid or for bad numbers.
NurbsSurface surfaceFromBlender(const BlenderSpline& spline, const std::string& name = "spline");

/// The parameters at which Blender's `to_mesh()` samples one direction:
/// N = count * resolution values from the domain start, step (t1-t0)/(N-1), or
/// (t1-t0)/N when cyclic.
std::vector<double> blenderTessellationParameters(int count, int order, bool cyclic, bool endpoint,
                                                  bool bezier, int resolution);

}  // namespace nurbs_atlas
