include(Catch)

# Catch2's runner, compiled once for the three test programs (it is the costliest file to compile).
add_library(nurbs_atlas_catch_main OBJECT main_test.cpp)
target_link_libraries(nurbs_atlas_catch_main PUBLIC Catch2::Catch2)

add_executable(nurbs_atlas_tests
  nurbs_test.cpp
  model_test.cpp
  tessellate_test.cpp
  flatten_test.cpp
  metrics_test.cpp
  io_bpt_test.cpp
  seams_test.cpp
  chart_stages_test.cpp
  charts_test.cpp
  pack_test.cpp
  options_test.cpp
  pattern_test.cpp
  fuzz_regression_test.cpp
)
target_compile_definitions(nurbs_atlas_tests PRIVATE NURBS_ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# White-box tests of internal helpers (polygon areas, the chart stages) include native/src.
target_include_directories(nurbs_atlas_tests PRIVATE ${PROJECT_SOURCE_DIR}/native/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(nurbs_atlas_tests PRIVATE nurbs_atlas_core nurbs_atlas_catch_main PkgConfig::dxflib PkgConfig::libpng)
target_compile_options(nurbs_atlas_tests PRIVATE ${NURBS_ATLAS_WARNINGS})
catch_discover_tests(nurbs_atlas_tests)

if(NURBS_ATLAS_CAD)
  add_executable(nurbs_atlas_cad_tests cad_test.cpp)
  target_compile_definitions(nurbs_atlas_cad_tests PRIVATE NURBS_ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(nurbs_atlas_cad_tests PRIVATE nurbs_atlas_cad nurbs_atlas_catch_main PkgConfig::dxflib)
  target_include_directories(nurbs_atlas_cad_tests PRIVATE ${PROJECT_SOURCE_DIR}/native/src ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(nurbs_atlas_cad_tests PRIVATE ${NURBS_ATLAS_WARNINGS})
  catch_discover_tests(nurbs_atlas_cad_tests)
  add_test(NAME cli_atlas_part COMMAND nurbs-atlas atlas part --out ${CMAKE_BINARY_DIR}/test_out/atlas_part)
  set_tests_properties(cli_atlas_part PROPERTIES
    PASS_REGULAR_EXPRESSION "overlaps within charts 0, between charts 0, flipped 0,")
  # The closed-face model: sphere 8 + torus 16 + cone 4 + cylinder 4 pieces, a clean atlas.
  add_test(NAME cli_atlas_closed COMMAND nurbs-atlas atlas closed --out ${CMAKE_BINARY_DIR}/test_out/atlas_closed)
  set_tests_properties(cli_atlas_closed PROPERTIES
    PASS_REGULAR_EXPRESSION "4 closed faces cut into 32 pieces.*overlaps within charts 0, between charts 0, flipped 0,")
endif()

if(NURBS_ATLAS_SUBD)
  add_executable(nurbs_atlas_subd_tests subd_test.cpp)
  target_compile_definitions(nurbs_atlas_subd_tests PRIVATE NURBS_ATLAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(nurbs_atlas_subd_tests PRIVATE nurbs_atlas_subd nurbs_atlas_catch_main)
  target_compile_options(nurbs_atlas_subd_tests PRIVATE ${NURBS_ATLAS_WARNINGS})
  catch_discover_tests(nurbs_atlas_subd_tests)
  add_test(NAME cli_atlas_subd_cube COMMAND nurbs-atlas atlas subd-cube --out ${CMAKE_BINARY_DIR}/test_out/atlas_subd_cube)
  set_tests_properties(cli_atlas_subd_cube PROPERTIES
    PASS_REGULAR_EXPRESSION "overlaps within charts 0, between charts 0, flipped 0,")
endif()

add_test(NAME cli_demo COMMAND nurbs-atlas demo --out ${CMAKE_BINARY_DIR}/test_out/demo)
add_test(NAME cli_flatten_demo COMMAND nurbs-atlas flatten demo --out ${CMAKE_BINARY_DIR}/test_out/flatten_demo)
set_tests_properties(cli_flatten_demo PROPERTIES PASS_REGULAR_EXPRESSION "grid fold-overs 0")
# The paper solver on the demo: as published (--allow-foldovers) it folds cells, with
# fold prevention (the default) it does not.
add_test(NAME cli_flatten_paper_published
         COMMAND nurbs-atlas flatten demo --solver paper --allow-foldovers --out ${CMAKE_BINARY_DIR}/test_out/flatten_paper_published)
set_tests_properties(cli_flatten_paper_published PROPERTIES PASS_REGULAR_EXPRESSION "grid fold-overs [1-9]")
add_test(NAME cli_flatten_paper_fold_free
         COMMAND nurbs-atlas flatten demo --solver paper --out ${CMAKE_BINARY_DIR}/test_out/flatten_paper_fold_free)
set_tests_properties(cli_flatten_paper_fold_free PROPERTIES PASS_REGULAR_EXPRESSION "grid fold-overs 0")
# The atlas on the embedded models, checked by the independent UV check it prints.
foreach(model demo box cylinder)
  add_test(NAME cli_atlas_${model} COMMAND nurbs-atlas atlas ${model} --out ${CMAKE_BINARY_DIR}/test_out/atlas_${model})
  set_tests_properties(cli_atlas_${model} PROPERTIES
    PASS_REGULAR_EXPRESSION "overlaps within charts 0, between charts 0, flipped 0,")
endforeach()
add_test(NAME cli_atlas_bad_strictness COMMAND nurbs-atlas atlas demo --strictness hard)
set_tests_properties(cli_atlas_bad_strictness PROPERTIES WILL_FAIL TRUE)
# Over three UDIM tiles: a clean atlas and one layout per tile.
add_test(NAME cli_atlas_tiles COMMAND nurbs-atlas atlas demo --tiles 3 --out ${CMAKE_BINARY_DIR}/test_out/atlas_tiles)
set_tests_properties(cli_atlas_tiles PROPERTIES
  PASS_REGULAR_EXPRESSION "overlaps within charts 0, between charts 0, flipped 0,.*atlas[.]1001[.]png.*atlas[.]1002[.]png.*atlas[.]1003[.]png")
add_test(NAME cli_atlas_bad_tiles COMMAND nurbs-atlas atlas demo --tiles 0)
set_tests_properties(cli_atlas_bad_tiles PROPERTIES WILL_FAIL TRUE)
# The sewing pattern from the command line: nested on a roll, SVG and DXF.
add_test(NAME cli_pattern_demo COMMAND nurbs-atlas pattern demo --roll-width 6000 --seam-allowance 10 --strictness strong
         --out ${CMAKE_BINARY_DIR}/test_out/pattern_demo)
set_tests_properties(cli_pattern_demo PROPERTIES
  PASS_REGULAR_EXPRESSION "nested on a roll 6000.0 mm wide: [0-9.]+ mm used, yield 0\\.[3-9].*pattern.dxf")
add_test(NAME cli_pattern_roll_too_narrow COMMAND nurbs-atlas pattern demo --roll-width 100 --out ${CMAKE_BINARY_DIR}/test_out/pattern_narrow)
set_tests_properties(cli_pattern_roll_too_narrow PROPERTIES WILL_FAIL TRUE)
# Bad input: a clear error and a non-zero exit, never a crash.
add_test(NAME cli_flatten_missing_file COMMAND nurbs-atlas flatten /nonexistent/model.bpt)
set_tests_properties(cli_flatten_missing_file PROPERTIES WILL_FAIL TRUE)
# An unknown format: exit 1 and a message saying what was expected.
add_test(NAME cli_unknown_format
         COMMAND sh -c "out=$($0 flatten model.xyz 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'expected a .bpt, .step, .iges or .brep file'"
                 $<TARGET_FILE:nurbs-atlas>)
add_test(NAME cli_bad_option COMMAND nurbs-atlas flatten demo --grid x)
set_tests_properties(cli_bad_option PROPERTIES WILL_FAIL TRUE)

if(NURBS_ATLAS_PYTHON)
  add_test(NAME python_binding
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/test_binding.py)
  set_tests_properties(python_binding PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/addon")
  add_test(NAME python_addon_core
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/test_core.py)
  set_tests_properties(python_addon_core PROPERTIES ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/addon")
  if(NURBS_ATLAS_CAD)
    # Damaged CAD files through the command line and the add-on's reader: never a signal.
    add_test(NAME cad_damage
             COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/test_cad_damage.py)
    set_tests_properties(cad_damage PROPERTIES TIMEOUT 900
                         ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/addon;NURBS_ATLAS_CLI=$<TARGET_FILE:nurbs-atlas>")
  endif()
endif()

if(NURBS_ATLAS_BLENDER_TESTS)
  find_program(BLENDER_EXECUTABLE blender REQUIRED)
  file(GLOB BLENDER_TEST_SCRIPTS ${PROJECT_SOURCE_DIR}/blender_tests/test_*.py)
  foreach(script ${BLENDER_TEST_SCRIPTS})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME blender_${name}
             COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
                     --python ${script} -- --addon-dir ${PROJECT_SOURCE_DIR}/addon
                     --out ${CMAKE_BINARY_DIR}/test_out/${name})
    set_tests_properties(blender_${name} PROPERTIES LABELS blender TIMEOUT 600)
  endforeach()
  # The zip a user installs (scripts/package.sh), installed as a user would: Preferences ›
  # Add-ons › Install in 3.4, as an extension in 4.2+ (below), into scratch user folders.
  add_test(NAME package_zip COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/package.sh ${CMAKE_BINARY_DIR}/dist)
  set_tests_properties(package_zip PROPERTIES FIXTURES_SETUP addon_zip)
  set(ADDON_ZIP ${CMAKE_BINARY_DIR}/dist/nurbs_atlas-0.1.0-linux-x86_64.zip)
  function(scratch_user_env out name)
    set(u ${CMAKE_BINARY_DIR}/test_out/user_${name})
    set(${out} "BLENDER_USER_CONFIG=${u}/config;BLENDER_USER_SCRIPTS=${u}/scripts;BLENDER_USER_EXTENSIONS=${u}/extensions;BLENDER_USER_DATAFILES=${u}/datafiles" PARENT_SCOPE)
  endfunction()
  scratch_user_env(env blender_install)
  add_test(NAME blender_install
           COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
                   --python ${PROJECT_SOURCE_DIR}/blender_tests/install/test_install.py -- --zip ${ADDON_ZIP}
                   --out ${CMAKE_BINARY_DIR}/test_out/install)
  set_tests_properties(blender_install PROPERTIES LABELS blender TIMEOUT 600 FIXTURES_REQUIRED addon_zip
                       ENVIRONMENT "${env}")
  # The same tests on Blender 4.5 LTS and 5.0 as Python modules (pip's bpy, in the virtual
  # environments scripts/setup.sh makes under venv/). Not there: the shared CAD models and the
  # bad-input catalogue, whose work happens in the CAD reader's child process and in the
  # native library, the same for every Blender.
  file(GLOB BPY_PYTHONS ${PROJECT_SOURCE_DIR}/venv/bpy-*/bin/python)
  foreach(py ${BPY_PYTHONS})
    get_filename_component(venv ${py} DIRECTORY)
    get_filename_component(venv ${venv} DIRECTORY)
    get_filename_component(version ${venv} NAME)
    string(REPLACE "bpy-" "" version ${version})
    string(REGEX REPLACE "^([0-9]+)\\.([0-9]+).*" "bpy\\1\\2" tag ${version})
    foreach(script ${BLENDER_TEST_SCRIPTS})
      get_filename_component(name ${script} NAME_WE)
      if(name STREQUAL "test_cad_shared" OR name STREQUAL "test_bad_input")
        continue()
      endif()
      scratch_user_env(env ${tag}_${name})
      add_test(NAME ${tag}_${name}
               COMMAND ${py} ${script} -- --addon-dir ${PROJECT_SOURCE_DIR}/addon
                       --out ${CMAKE_BINARY_DIR}/test_out/${tag}_${name})
      set_tests_properties(${tag}_${name} PROPERTIES LABELS "blender;${tag}" TIMEOUT 600 ENVIRONMENT "${env}")
    endforeach()
    scratch_user_env(env ${tag}_install)
    add_test(NAME ${tag}_install
             COMMAND ${py} ${PROJECT_SOURCE_DIR}/blender_tests/install/test_install.py -- --zip ${ADDON_ZIP}
                     --out ${CMAKE_BINARY_DIR}/test_out/${tag}_install)
    set_tests_properties(${tag}_install PROPERTIES LABELS "blender;${tag}" TIMEOUT 600
                         FIXTURES_REQUIRED addon_zip ENVIRONMENT "${env}")
  endforeach()
  # In Blender's real window on a virtual screen (headless runs have no viewport to paint in).
  find_program(XVFB_RUN xvfb-run REQUIRED)
  add_test(NAME blender_window_paint
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x900x24" ${BLENDER_EXECUTABLE} --factory-startup
                   --python ${PROJECT_SOURCE_DIR}/blender_tests/window/test_paint.py -- --addon-dir ${PROJECT_SOURCE_DIR}/addon)
  set_tests_properties(blender_window_paint PROPERTIES LABELS blender TIMEOUT 600
                       ENVIRONMENT "BLENDER_USER_CONFIG=${CMAKE_BINARY_DIR}/test_out/window_config;BLENDER_USER_SCRIPTS=${CMAKE_BINARY_DIR}/test_out/window_scripts")
  # Esc from the window: events simulated (the window then ignores the virtual screen's input).
  add_test(NAME blender_window_cancel
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x900x24" ${BLENDER_EXECUTABLE} --factory-startup --enable-event-simulate
                   --python ${PROJECT_SOURCE_DIR}/blender_tests/window/test_cancel.py -- --addon-dir ${PROJECT_SOURCE_DIR}/addon)
  set_tests_properties(blender_window_cancel PROPERTIES LABELS blender TIMEOUT 600
                       ENVIRONMENT "BLENDER_USER_CONFIG=${CMAKE_BINARY_DIR}/test_out/window_cancel_config;BLENDER_USER_SCRIPTS=${CMAKE_BINARY_DIR}/test_out/window_cancel_scripts")
endif()

if(NURBS_ATLAS_BLENDER_TESTS AND NURBS_ATLAS_PYTHON)
  # The benchmark end to end on the embedded models (no timing asserted): it runs, every
  # method gives a measured layout, cancellation is honoured mid-run, the reports exist.
  add_test(NAME bench_quick
           COMMAND nurbs-atlas bench --quick --no-render --scaling 10,30 --out ${CMAKE_BINARY_DIR}/test_out/bench)
  set_tests_properties(bench_quick PROPERTIES FIXTURES_SETUP bench TIMEOUT 600 LABELS blender)
  add_test(NAME bench_check
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/python/check_bench.py
                   ${CMAKE_BINARY_DIR}/test_out/bench)
  set_tests_properties(bench_check PROPERTIES FIXTURES_REQUIRED bench
                       ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/addon")
endif()
