# The only code that includes Open CASCADE.
add_library(nurbs_atlas_cad STATIC src/cad_read.cpp)
target_include_directories(nurbs_atlas_cad PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(nurbs_atlas_cad SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(nurbs_atlas_cad PUBLIC nurbs_atlas_core
  PRIVATE TKXDESTEP TKXDEIGES TKXCAF TKVCAF TKLCAF TKCAF TKCDF TKV3d TKService TKSTEP TKIGES TKXSBase TKShHealing TKMesh TKBO TKFillet TKPrim TKTopAlgo TKBRep TKGeomAlgo TKGeomBase TKG3d TKG2d TKMath TKernel)
target_compile_options(nurbs_atlas_cad PRIVATE ${NURBS_ATLAS_WARNINGS})
set_target_properties(nurbs_atlas_cad PROPERTIES POSITION_INDEPENDENT_CODE ON)
