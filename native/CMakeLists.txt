# The core: Eigen; Clipper (polygon union and offset), dxflib (DXF) and libpng for the sewing pattern and pictures.
add_library(nurbs_atlas_core STATIC
  src/nurbs.cpp
  src/model.cpp
  src/shapes.cpp
  src/tessellate.cpp
  src/mesh_refine.cpp
  src/json.cpp
  src/run_context.cpp
  src/flatten.cpp
  src/texture_fit.cpp
  src/metrics.cpp
  src/io_bpt.cpp
  src/io_blender.cpp
  src/model_io.cpp
  src/polygon.cpp
  src/seams.cpp
  src/charts/adjustment.cpp
  src/charts/charts.cpp
  src/charts/checks.cpp
  src/charts/orientation.cpp
  src/charts/overlap.cpp
  src/charts/placement.cpp
  src/charts/relax.cpp
  src/charts/segmentation.cpp
  src/atlas.cpp
  src/options.cpp
  src/pack.cpp
  src/pattern.cpp
  src/pattern_write.cpp
  src/raster.cpp
  src/uv_check.cpp
)
target_include_directories(nurbs_atlas_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(nurbs_atlas_core PUBLIC Eigen3::Eigen Threads::Threads
                                        PRIVATE PkgConfig::polyclipping PkgConfig::dxflib PkgConfig::libpng)
target_compile_options(nurbs_atlas_core PRIVATE ${NURBS_ATLAS_WARNINGS})
set_target_properties(nurbs_atlas_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The metrics' quadrature computes square roots over whole grids of nodes: without errno
# (never read in this project) the compiler can vectorise them.
set_source_files_properties(src/metrics.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

if(NURBS_ATLAS_CAD)
  add_subdirectory(cad)
endif()
if(NURBS_ATLAS_SUBD)
  add_subdirectory(subd)
endif()

add_executable(nurbs-atlas cli/main.cpp cli/contain.cpp cli/serve.cpp)
target_link_libraries(nurbs-atlas PRIVATE nurbs_atlas_core)
target_compile_definitions(nurbs-atlas PRIVATE NURBS_ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(NURBS_ATLAS_CAD)
  # mesh-brep reads models back from JSON (nlohmann-json3-dev, header-only).
  find_package(nlohmann_json 3 REQUIRED)
  target_sources(nurbs-atlas PRIVATE cli/model_json.cpp)
  target_link_libraries(nurbs-atlas PRIVATE nurbs_atlas_cad nlohmann_json::nlohmann_json)
  target_compile_definitions(nurbs-atlas PRIVATE NURBS_ATLAS_HAS_CAD=1)
endif()
if(NURBS_ATLAS_SUBD)
  target_link_libraries(nurbs-atlas PRIVATE nurbs_atlas_subd)
  target_compile_definitions(nurbs-atlas PRIVATE NURBS_ATLAS_HAS_SUBD=1)
endif()
target_compile_options(nurbs-atlas PRIVATE ${NURBS_ATLAS_WARNINGS})

if(NURBS_ATLAS_PYTHON)
  # The extension lands inside the add-on package, so addon/ is Blender's add-on folder as it is.
  # One source per area of the binding; the CAD and subdivision areas only with their libraries.
  pybind11_add_module(_native MODULE python/module.cpp python/numpy_interop.cpp python/bind_nurbs.cpp
                      python/bind_model.cpp python/bind_options.cpp python/bind_flatten.cpp python/bind_atlas.cpp)
  target_link_libraries(_native PRIVATE nurbs_atlas_core)
  if(NURBS_ATLAS_CAD)
    target_sources(_native PRIVATE python/bind_cad.cpp)
    target_link_libraries(_native PRIVATE nurbs_atlas_cad)
    target_compile_definitions(_native PRIVATE NURBS_ATLAS_HAS_CAD=1)
  endif()
  if(NURBS_ATLAS_SUBD)
    target_sources(_native PRIVATE python/bind_subd.cpp)
    target_link_libraries(_native PRIVATE nurbs_atlas_subd)
    target_compile_definitions(_native PRIVATE NURBS_ATLAS_HAS_SUBD=1)
  endif()
  target_compile_options(_native PRIVATE ${NURBS_ATLAS_WARNINGS})
  set_target_properties(_native PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/addon/nurbs_atlas)
endif()

if(NURBS_ATLAS_PYTHON AND NURBS_ATLAS_CAD)
  # The add-on reads CAD files through the command line in a child process (read-cad), so a
  # copy of it travels inside the add-on package.
  add_custom_command(TARGET nurbs-atlas POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:nurbs-atlas> ${PROJECT_SOURCE_DIR}/addon/nurbs_atlas/nurbs-atlas)
endif()
