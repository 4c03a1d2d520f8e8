# The only code that includes OpenSubdiv.
add_library(nurbs_atlas_subd STATIC src/subd.cpp)
target_include_directories(nurbs_atlas_subd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nurbs_atlas_subd PUBLIC nurbs_atlas_core PRIVATE OpenSubdiv_osdCPU)
target_compile_options(nurbs_atlas_subd PRIVATE ${NURBS_ATLAS_WARNINGS})
set_target_properties(nurbs_atlas_subd PROPERTIES POSITION_INDEPENDENT_CODE ON)
