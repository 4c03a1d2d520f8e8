// Python bindings of NURBS Atlas: conversion and validation only, no algorithms.
// Arrays are float64/int32 numpy arrays; nothing loops over elements in Python. Each area
// binds itself (bind_*.cpp); the CAD and subdivision areas are built only with their libraries.
#include <pybind11/pybind11.h>

#include "nurbs_atlas/nurbs.h"

#include "binding.h"

PYBIND11_MODULE(_native, m) {
    m.doc() = "NURBS Atlas native core: NURBS evaluation, models, validation, tessellation.";
    m.attr("MAX_ORDER") = nurbs_atlas::kMaxOrder;
    using namespace nurbs_atlas::binding;
    bindNurbs(m);
    bindModel(m);
#ifdef NURBS_ATLAS_HAS_CAD
    bindCad(m);
#endif
    bindOptions(m);
    bindFlatten(m);
    bindAtlas(m);
#ifdef NURBS_ATLAS_HAS_SUBD
    bindSubd(m);
#endif
}
