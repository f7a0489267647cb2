# Integration tests of the needlebench CLI (ctest -L integration). Included by the top-level
# CMakeLists.txt; each test runs the built executable through a small bash script.
find_program(NB_BASH bash REQUIRED)
set(NB_IT_DIR ${CMAKE_SOURCE_DIR}/tests/integration)
set(NB_EXPECT ${NB_BASH} ${NB_IT_DIR}/expect_exit.sh)
set(NB_EXE $<TARGET_FILE:needlebench>)

# (a) One off-screen frame.
add_test(NAME it_render_frame
         COMMAND ${NB_EXPECT} -f ${CMAKE_BINARY_DIR}/it_frame.png 0
                 ${NB_EXE} render --camera endo_left --out ${CMAKE_BINARY_DIR}/it_frame.png)

# (b) Bad input: exit status 2 and one stderr line naming what was wrong.
add_test(NAME it_bad_camera
         COMMAND ${NB_EXPECT} -m nope_cam 2
                 ${NB_EXE} render --camera nope_cam --out ${CMAKE_BINARY_DIR}/it_bad_camera.png)
add_test(NAME it_missing_model
         COMMAND ${NB_EXPECT} -m /nonexistent.xml 2
                 ${NB_EXE} render --model /nonexistent.xml --out ${CMAKE_BINARY_DIR}/it_nomodel.png)
add_test(NAME it_malformed_yaml
         COMMAND ${NB_BASH} ${NB_IT_DIR}/bad_experiment.sh malformed ${CMAKE_BINARY_DIR} ${NB_EXE})
add_test(NAME it_unknown_key
         COMMAND ${NB_BASH} ${NB_IT_DIR}/bad_experiment.sh unknown_key ${CMAKE_BINARY_DIR}
                 ${NB_EXE})
add_test(NAME it_utf8_label
         COMMAND ${NB_BASH} ${NB_IT_DIR}/bad_experiment.sh utf8_label ${CMAKE_BINARY_DIR}
                 ${NB_EXE} ${CMAKE_SOURCE_DIR})
add_test(NAME it_plan_without_seed COMMAND ${NB_EXPECT} -m --trial-seed 2 ${NB_EXE} plan)
add_test(NAME it_out_not_utf8
         COMMAND ${NB_BASH} ${NB_IT_DIR}/out_not_utf8.sh ${CMAKE_BINARY_DIR}/it_out_not_utf8
                 ${NB_EXE} ${CMAKE_SOURCE_DIR})

# (c) The generated scene compiles with MuJoCo's own tool (libmujoco-samples).
add_test(NAME it_model_write
         COMMAND ${NB_EXPECT} -f ${CMAKE_BINARY_DIR}/scene.xml 0
                 ${NB_EXE} model --out ${CMAKE_BINARY_DIR}/scene.xml)
set_tests_properties(it_model_write PROPERTIES FIXTURES_SETUP nb_scene_xml)
find_program(NB_MUJOCO_COMPILE mujoco-compile)
if(NB_MUJOCO_COMPILE)
  add_test(NAME it_model_mujoco_compile
           COMMAND ${NB_BASH} ${NB_IT_DIR}/compile_model.sh ${NB_MUJOCO_COMPILE}
                   ${CMAKE_BINARY_DIR}/scene.xml ${CMAKE_BINARY_DIR}/scene.mjb)
  set_tests_properties(it_model_mujoco_compile PROPERTIES FIXTURES_REQUIRED nb_scene_xml)
else()
  message(STATUS "mujoco-compile not found (Debian libmujoco-samples): it_model_mujoco_compile skipped")
endif()

# The plan command and the frame recorder, on the built-in defaults and the smoke experiment.
add_test(NAME it_plan_json
         COMMAND ${NB_EXPECT} -f ${CMAKE_BINARY_DIR}/it_plan.json 0
                 ${NB_EXE} plan --trial-seed 1 --json ${CMAKE_BINARY_DIR}/it_plan.json)
add_test(NAME it_trial_frames
         COMMAND ${NB_EXPECT} -f ${CMAKE_BINARY_DIR}/it_frames/trial.mp4 0
                 ${NB_EXE} trial -f ${CMAKE_SOURCE_DIR}/experiments/smoke.yaml --condition 0
                 --trial 0 --frames ${CMAKE_BINARY_DIR}/it_frames --frames-every 500)

# bench --json: the figures for scripts, reproducible plans, and a bad path refused.
find_program(NB_PYTHON3 python3 REQUIRED)
add_test(NAME it_bench_json
         COMMAND ${NB_BASH} ${NB_IT_DIR}/bench_json.sh ${CMAKE_BINARY_DIR}/it_bench_json ${NB_EXE}
                 ${NB_PYTHON3})

# (c2) The stereo and the fused tracker in a batch: the same trials at --jobs 1 and 2.
add_test(NAME it_stereo_jobs
         COMMAND ${NB_BASH} ${NB_IT_DIR}/stereo_jobs.sh ${CMAKE_BINARY_DIR}/it_stereo_jobs ${NB_EXE}
                 ${CMAKE_SOURCE_DIR})
add_test(NAME it_fused_jobs
         COMMAND ${NB_BASH} ${NB_IT_DIR}/stereo_jobs.sh ${CMAKE_BINARY_DIR}/it_fused_jobs ${NB_EXE}
                 ${CMAKE_SOURCE_DIR} tiny_fused)
# A grid cell with tool localization (tracker.tools): the same trials at --jobs 1 and 2, and
# the tools localized in them (their "tools:" events).
add_test(NAME it_tools_jobs
         COMMAND ${NB_BASH} ${NB_IT_DIR}/stereo_jobs.sh ${CMAKE_BINARY_DIR}/it_tools_jobs ${NB_EXE}
                 ${CMAKE_SOURCE_DIR} tiny_tools)

# (d) Sharding (tests/integration/sharding.sh): the smoke experiment unsharded (shared with
# test_regression), in 4 shards through scripts/parallel (GNU parallel) and merged, compared
# trial for trial and summary for summary; merge's refusals; a shard interrupted and resumed;
# a sharded grid and its heat map. Bad --shard and grid values are bad input.
find_program(NB_GNU_PARALLEL parallel)
if(NOT NB_GNU_PARALLEL)
  message(WARNING "GNU parallel not found (scripts/setup installs it): the sharding tests will fail")
endif()
set(NB_SHARDING ${NB_BASH} ${NB_IT_DIR}/sharding.sh)
set(NB_SHARDING_ARGS ${CMAKE_BINARY_DIR}/it_sharding ${NB_EXE} ${CMAKE_SOURCE_DIR})
add_test(NAME it_smoke_reference COMMAND ${NB_SHARDING} reference ${NB_SHARDING_ARGS})
add_test(NAME it_shard_parallel_merge COMMAND ${NB_SHARDING} parallel ${NB_SHARDING_ARGS})
add_test(NAME it_merge_refusals COMMAND ${NB_SHARDING} refusals ${NB_SHARDING_ARGS})
add_test(NAME it_shard_killed_resumed COMMAND ${NB_SHARDING} killed ${NB_SHARDING_ARGS})
add_test(NAME it_plot_grid COMMAND ${NB_SHARDING} plot_grid ${NB_SHARDING_ARGS})
add_test(NAME it_provenance COMMAND ${NB_SHARDING} provenance ${NB_SHARDING_ARGS})
set_tests_properties(it_provenance PROPERTIES
                     FIXTURES_REQUIRED "nb_smoke_reference;nb_smoke_shards")
set_tests_properties(it_smoke_reference PROPERTIES FIXTURES_SETUP nb_smoke_reference)
set_tests_properties(it_shard_parallel_merge PROPERTIES
                     FIXTURES_REQUIRED nb_smoke_reference FIXTURES_SETUP nb_smoke_shards)
set_tests_properties(it_merge_refusals PROPERTIES FIXTURES_REQUIRED nb_smoke_shards)
set_tests_properties(it_shard_killed_resumed PROPERTIES
                     FIXTURES_REQUIRED "nb_smoke_reference;nb_smoke_shards")
add_test(NAME it_bad_shard
         COMMAND ${NB_EXPECT} -m "--shard '4/4': K must be in [0, N-1]" 2
                 ${NB_EXE} run ${CMAKE_SOURCE_DIR}/experiments/smoke.yaml --shard 4/4
                 --out ${CMAKE_BINARY_DIR}/it_bad_shard)
add_test(NAME it_malformed_shard
         COMMAND ${NB_EXPECT} -m "--shard '1:4': expected K/N" 2
                 ${NB_EXE} run ${CMAKE_SOURCE_DIR}/experiments/smoke.yaml --shard 1:4
                 --out ${CMAKE_BINARY_DIR}/it_bad_shard)
add_test(NAME it_bad_grid_value
         COMMAND ${NB_BASH} ${NB_IT_DIR}/bad_experiment.sh grid_value ${CMAKE_BINARY_DIR}
                 ${NB_EXE})

# (d2) The key reference in experiments/README.md is the schema's (description/schema.hpp). It
# lists the executor types of this binary: the examples' and the Python one included.
if(NB_EXAMPLES AND NB_PYTHON)
  add_test(NAME it_schema_doc
           COMMAND ${NB_BASH} ${NB_IT_DIR}/schema_doc.sh ${NB_EXE}
                   ${CMAKE_SOURCE_DIR}/experiments/README.md)
  set(NB_IT_SCHEMA_TESTS it_schema_doc)
endif()

# (e) Executors chosen by name in YAML: the C++ example, a Python executor in the CLI.
set(NB_EXECUTORS ${NB_BASH} ${NB_IT_DIR}/executors.sh)
set(NB_IT_EXECUTOR_TESTS "")
if(NB_EXAMPLES)
  add_test(NAME it_example_executor
           COMMAND ${NB_EXECUTORS} cpp ${CMAKE_BINARY_DIR}/it_example_executor ${NB_EXE}
                   ${CMAKE_SOURCE_DIR})
  list(APPEND NB_IT_EXECUTOR_TESTS it_example_executor)
endif()
if(NB_PYTHON)
  add_test(NAME it_python_executor
           COMMAND ${NB_EXECUTORS} python ${CMAKE_BINARY_DIR}/it_python_executor ${NB_EXE}
                   ${CMAKE_SOURCE_DIR})
  add_test(NAME it_python_bad_module
           COMMAND ${NB_EXECUTORS} bad_python ${CMAKE_BINARY_DIR}/it_python_bad ${NB_EXE}
                   ${CMAKE_SOURCE_DIR})
  list(APPEND NB_IT_EXECUTOR_TESTS it_python_executor it_python_bad_module)
endif()

# (f) No committed result older than its physics (reports/results_check.hpp): every summary
# under results/ carries this binary's physics fingerprint, or its README keeps it as a
# historical record ("Historical record: <why>", results/README.md).
add_test(NAME results_fingerprints
         COMMAND ${NB_EXE} check-results ${CMAKE_SOURCE_DIR}/results --root ${CMAKE_SOURCE_DIR})
set_tests_properties(results_fingerprints PROPERTIES LABELS results TIMEOUT 300)

set(NB_IT_TESTS ${NB_IT_EXECUTOR_TESTS} ${NB_IT_SCHEMA_TESTS} it_render_frame it_bad_camera
    it_missing_model it_malformed_yaml it_unknown_key it_utf8_label
    it_plan_without_seed it_out_not_utf8 it_model_write it_plan_json it_trial_frames it_smoke_reference
    it_shard_parallel_merge it_merge_refusals it_shard_killed_resumed it_plot_grid it_provenance
    it_bad_shard
    it_malformed_shard it_bad_grid_value it_stereo_jobs it_fused_jobs)
if(NB_MUJOCO_COMPILE)
  list(APPEND NB_IT_TESTS it_model_mujoco_compile)
endif()
set_tests_properties(${NB_IT_TESTS} PROPERTIES LABELS integration TIMEOUT 300)
# Whole smoke runs: room for a loaded machine (about 1 min each at 2 jobs on an idle one).
set_tests_properties(it_smoke_reference it_shard_parallel_merge it_shard_killed_resumed
                     PROPERTIES TIMEOUT 900)

# (g) Installing (README "Installing"): cmake --install into a prefix under the build directory,
# then examples/executors built out of tree against it with find_package(needlebench) and run.
set(NB_IT_INSTALL_PYTHON "")
if(NB_PYTHON)
  set(NB_IT_INSTALL_PYTHON ${PYTHON_EXECUTABLE})
endif()
add_test(NAME it_install_find_package
         COMMAND ${NB_BASH} ${NB_IT_DIR}/install.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                 ${NB_IT_INSTALL_PYTHON})
set_tests_properties(it_install_find_package PROPERTIES LABELS "integration;install" TIMEOUT 600)
# The red team's C++ routes (tests/red_team): built against an installed prefix, each refused at
# compile time but the control, which is written the documented way.
add_test(NAME it_red_team_cpp
         COMMAND ${NB_BASH} ${NB_IT_DIR}/red_team.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(it_red_team_cpp PROPERTIES LABELS "integration;install;red_team" TIMEOUT 600)

# (h) Fuzzing (scripts/fuzz, python3-hypothesis): 500 generated cases over every input surface
# (experiment YAML with grids, lists and includes; --set; --shard; merge's trials.jsonl and shard
# manifests; the Python loaders), each ending in success or one located line with exit 2, never
# a crash, hang, exit 1 or partial output. Runs 4 real trials once (the shards merge mutates).
if(NB_PYTHON)
  add_test(NAME fuzz_500
           COMMAND ${PYTHON_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/fuzz 500 --seed 1 --jobs 2
                   --build ${CMAKE_BINARY_DIR} --work ${CMAKE_BINARY_DIR}/fuzz/ctest)
  set_tests_properties(fuzz_500 PROPERTIES LABELS "fuzz" TIMEOUT 600)
endif()
