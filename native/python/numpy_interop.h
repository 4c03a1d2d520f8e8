#pragma once
// Conversions between numpy arrays / Python containers and the core's types, with the
// shape checks that name the argument (InvalidInput, which the module turns into ValueError).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>  // every unit that converts, the same casters (a vector in a dict)

#include <array>
#include <string>
#include <vector>

#include "nurbs_atlas/errors.h"
#include "nurbs_atlas/metrics.h"
#include "nurbs_atlas/tessellate.h"
#include "nurbs_atlas/uv_check.h"

namespace nurbs_atlas::binding {

namespace py = pybind11;

using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IArray = py::array_t<int32_t, py::array::c_style | py::array::forcecast>;

[[noreturn]] void shapeError(const std::string& what, const std::string& expected, const py::array& a);

/// Checks that `a` is (rows, cols) — rows < 0 means any — and returns rows.
py::ssize_t requireShape(const DArray& a, const std::string& what, py::ssize_t rows, py::ssize_t cols);

std::vector<double> toVector(const DArray& a, const std::string& what);

DArray matrix(py::ssize_t rows, py::ssize_t cols);

DArray fromVector(const std::vector<double>& v);

py::list problemList(const std::vector<Problem>& problems);

py::dict metricsDict(const DistortionMetrics& m);

DArray points2(const std::vector<Eigen::Vector2d>& pts, int rows, int cols);

py::dict meshDict(const Tessellation& t, const std::vector<Eigen::Vector2d>& uvs);

/// A mesh dict (as meshDict writes, without "uvs") read back, every array's shape checked.
Tessellation tessellationFrom(const py::dict& d);

/// A triangle mesh with UVs: positions (n, 3), uvs (n, 2), triangles (m, 3) of vertex indices,
/// every shape and index checked.
struct UvMesh {
    std::vector<Eigen::Vector3d> positions;
    std::vector<Eigen::Vector2d> uvs;
    std::vector<std::array<int, 3>> triangles;
};
UvMesh uvMeshFrom(const DArray& positions, const DArray& uvs, const IArray& triangles);

/// The independent UV check's figures as a dict (Atlas.check() and uv_check()).
py::dict uvCheckDict(const UvCheck& c);

}  // namespace nurbs_atlas::binding
