# The wonder command-line program: run, eval, merge, gap, payload, scene, links, train,
# train-mappo, train-magi, recall.
# One file per subcommand (commands.hpp); train.cpp only with the learned components.
add_executable(wonder_cli main.cpp run.cpp eval.cpp merge.cpp gap.cpp payload.cpp scene.cpp
  links.cpp)
set_target_properties(wonder_cli PROPERTIES OUTPUT_NAME wonder)
add_executable(wonder::cli ALIAS wonder_cli)
target_link_libraries(wonder_cli PRIVATE CLI11::CLI11 wonder::swarm wonder::draw
  wonder_project_settings)
# With the learned component: `wonder train` and --model (the wonder-jepa method).
if(TARGET wonder::training)
  target_sources(wonder_cli PRIVATE train.cpp recall.cpp)
  target_link_libraries(wonder_cli PRIVATE wonder::training)
  # The weights `wonder run` uses by default: models/ of the source tree in a build tree.
  target_compile_definitions(wonder_cli PRIVATE WONDER_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  target_compile_definitions(wonder_cli PRIVATE WONDER_HAVE_LEARNED)
endif()
# Optional: under mpirun the sweeps split their work items over the ranks (mpi_world.hpp). MPI
# is initialised only when a launcher started the process, so without mpirun nothing changes.
if(WONDER_WITH_MPI)
  # The CXX component: the project enables no C compiler; only the C API is used (mpi.h).
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    target_link_libraries(wonder_cli PRIVATE MPI::MPI_CXX)
    target_compile_definitions(wonder_cli PRIVATE WONDER_HAVE_MPI)
    message(STATUS "wonder: the wonder program runs its sweeps under mpirun (MPI ${MPI_CXX_VERSION})")
  else()
    message(STATUS "wonder: no MPI found; sweeps run as one process or as --shard i/N")
  endif()
endif()
install(TARGETS wonder_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Bad input must give a message naming the problem and a non-zero exit, never a crash.
if(WONDER_BUILD_TESTS)
  set(wonder_cli_bad_input
    "unknown_method|run --method no-such-method --no-png -q|unknown method 'no-such-method'"
    "missing_scene|run --scene /nonexistent/city.geojson --no-png -q|scene file '/nonexistent/city.geojson' does not exist"
    "negative_steps|run --steps -5 --no-png -q|--steps must be between 0 and 100000 \\(got -5\\)"
    "negative_seed|run --seed -1 --no-png -q|--seed: must be a non-negative integer \\(got -1\\)"
    "unknown_flag|run --no-such-flag|The following argument was not expected: --no-such-flag"
    "eval_unknown_method|eval --methods flocking,bogus -q|unknown method 'bogus'"
    "bad_seeds|eval --seeds 3-1 -q|--seeds: range '3-1' is empty"
    "bad_shard|eval --shard 2/2 -q|--shard: expected i/N with 0 <= i < N \\(got '2/2'\\)"
    "merge_not_a_sweep|merge /nonexistent/shard|/nonexistent/shard holds no sweep.json"
    "bad_up_axis|scene --up-axis x|--up-axis: x not in"
    "learned_without_model|run --method wonder --models /nonexistent/models --no-png -q|unknown method .wonder.*wonder needs its model file wonder.wnn in --models DIR")
  if(TARGET wonder::training)
    # The shipped weights of models/ load in this build and were trained under its default
    # simulator configuration (else they warn): retrain them (scripts/train-models.sh) after
    # changing either. Every shipped method is listed (WONDER's files, then MAPPO's and MAGI's).
    add_test(NAME cli/shipped_models_match COMMAND wonder_cli run --list-methods)
    set_tests_properties(cli/shipped_models_match PROPERTIES
      PASS_REGULAR_EXPRESSION "wonder-no-alternating .*\nmappo .*\nmagi .*\nwonder-dr "
      FAIL_REGULAR_EXPRESSION "warning|error")
    # A sweep's manifest names only its own methods' model files (apps/wonder/sweep.hpp).
    add_test(NAME cli/resume_models COMMAND "${CMAKE_COMMAND}" -DWONDER=$<TARGET_FILE:wonder_cli>
      -DMODELS=${PROJECT_SOURCE_DIR}/models -DOUT=resume-models
      -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/resume_models.cmake")
    set_tests_properties(cli/resume_models PROPERTIES TIMEOUT 300
      PASS_REGULAR_EXPRESSION "resume_models: only the sweep's own model files count")
    # A file of the models folder that does not load warns and leaves the other methods usable.
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/stale-models/wonder.wnn" "not a model\n")
    add_test(NAME cli/stale_model_in_folder COMMAND wonder_cli run --list-methods
      --models "${CMAKE_CURRENT_BINARY_DIR}/stale-models")
    set_tests_properties(cli/stale_model_in_folder PROPERTIES PASS_REGULAR_EXPRESSION
      "warning: .*stale-models/wonder.wnn: byte 0: not a wonder model file.*unavailable.*flocking")
    list(APPEND wonder_cli_bad_input
      "missing_model|run --model /nonexistent/model.wnn --no-png -q|cannot open model file /nonexistent/model.wnn"
      "train_zero_epochs|train --epochs 0 -q|--epochs must be between 1 and 100000 \\(got 0\\)"
      "train_bad_variant|train --variant vae -q|--variant must be jepa or dr \\(got 'vae'\\)"
      "train_mappo_zero_updates|train-mappo --updates 0 -q|--updates must be between 1 and 1000000 \\(got 0\\)"
      "train_magi_zero_updates|train-magi --updates 0 -q|--updates must be between 1 and 1000000 \\(got 0\\)"
      "recall_without_models|recall --models /nonexistent/models -q|no world model found")
  endif()
  foreach(entry IN LISTS wonder_cli_bad_input)
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 name)
    list(GET parts 1 args)
    list(GET parts 2 message)
    separate_arguments(args UNIX_COMMAND "${args}")
    # The message check and the exit code are two tests: ctest cannot ask for both at once.
    add_test(NAME cli/bad_input/${name} COMMAND wonder_cli ${args})
    set_tests_properties(cli/bad_input/${name} PROPERTIES WILL_FAIL TRUE TIMEOUT 60)
    add_test(NAME cli/bad_input/${name}_message COMMAND wonder_cli ${args})
    set_tests_properties(cli/bad_input/${name}_message PROPERTIES
      PASS_REGULAR_EXPRESSION "${message}" TIMEOUT 60)
  endforeach()
  add_test(NAME cli/help COMMAND wonder_cli run --help)
  set_tests_properties(cli/help PROPERTIES PASS_REGULAR_EXPRESSION "--method")
  # `wonder scene` prints the load report: here the padding warning of the Brussels export.
  add_test(NAME cli/scene_report COMMAND wonder_cli scene
    --scene "${PROJECT_SOURCE_DIR}/data/osm-brussels-place-saint-jean.geojson")
  set_tests_properties(cli/scene_report PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "heights: 58 from `height`.*85.8 % of the 700 m x 700 m window lies outside")
  add_test(NAME cli/eval_shards COMMAND "${CMAKE_COMMAND}" -DWONDER=$<TARGET_FILE:wonder_cli>
    -DOUT=eval-shards -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/eval_shards.cmake")
  set_tests_properties(cli/eval_shards PROPERTIES TIMEOUT 600)
  if(WONDER_WITH_MPI AND MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
    add_test(NAME cli/eval_mpi COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tests/eval_mpi.sh"
      $<TARGET_FILE:wonder_cli> eval-mpi "${MPIEXEC_EXECUTABLE}")
    # Its mpirun launches use both cores; RUN_SERIAL keeps ctest -j from adding more.
    set_tests_properties(cli/eval_mpi PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
      PASS_REGULAR_EXPRESSION "resumed with 3 ranks: the same files")
  endif()
  # gap (and recall, on the shipped models) whole, sharded, resumed and under mpirun.
  set(wonder_mpiexec "")
  if(WONDER_WITH_MPI AND MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
    set(wonder_mpiexec "${MPIEXEC_EXECUTABLE}")
  endif()
  set(wonder_item_models "")
  if(TARGET wonder::training)
    set(wonder_item_models "${PROJECT_SOURCE_DIR}/models")
  endif()
  add_test(NAME cli/item_sweeps COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tests/item_sweeps.sh"
    $<TARGET_FILE:wonder_cli> item-sweeps "${wonder_mpiexec}" "${wonder_item_models}")
  set_tests_properties(cli/item_sweeps PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "item sweeps: the same bytes every way")
  add_test(NAME cli/payload COMMAND wonder_cli payload)
  set_tests_properties(cli/payload PROPERTIES PASS_REGULAR_EXPRESSION "270.336")
  if(TARGET wonder::training)
    # Stage 1 end to end at a tiny size, the recall of what it wrote, then an episode of the
    # learned ablation that needs no election (the model file holds no election yet).
    # All three stages at the smallest sizes: one PPO update of one rollout, one alternation.
    # A fresh directory each run: wonder train resumes from what it finds, and files of an
    # older build's configuration are (rightly) refused.
    add_test(NAME cli/train_tiny_clean COMMAND "${CMAKE_COMMAND}" -E rm -rf train-tiny)
    set_tests_properties(cli/train_tiny_clean PROPERTIES FIXTURES_SETUP tiny_clean)
    add_test(NAME cli/train_tiny COMMAND wonder_cli train --train-scenes 1 --val-scenes 1
      --uavs 4 --warmup 5 --steps 5 --epochs 3 --latent 8 --hidden 16 --ppo-updates 1
      --ppo-episodes 1 --alternations 1 --fresh-episodes 1 --refine-epochs 1 --jobs 2 -q
      --out train-tiny)
    set_tests_properties(cli/train_tiny PROPERTIES FIXTURES_SETUP tiny_model
      FIXTURES_REQUIRED tiny_clean TIMEOUT 600
      PASS_REGULAR_EXPRESSION "wrote train-tiny/wonder.wnn, wonder-stage2.wnn")
    add_test(NAME cli/train_resumes COMMAND "${CMAKE_COMMAND}" -DWONDER=$<TARGET_FILE:wonder_cli>
      -DOUT=train-resume -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/train_resume.cmake")
    set_tests_properties(cli/train_resumes PROPERTIES TIMEOUT 600)
    # MAPPO (issue 13) at a tiny size: the file loads as `mappo`, the curve has its rows, and
    # the same seed gives the same files with other --jobs and after a resume.
    add_test(NAME cli/train_mappo COMMAND "${CMAKE_COMMAND}" -DWONDER=$<TARGET_FILE:wonder_cli>
      -DOUT=train-mappo -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/train_mappo.cmake")
    set_tests_properties(cli/train_mappo PROPERTIES TIMEOUT 600
      PASS_REGULAR_EXPRESSION "train-mappo: same seed, same files")
    # MAGI (issue 13) the same way, by the same script.
    add_test(NAME cli/train_magi COMMAND "${CMAKE_COMMAND}" -DWONDER=$<TARGET_FILE:wonder_cli>
      -DOUT=train-magi -DKIND=magi -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/train_mappo.cmake")
    set_tests_properties(cli/train_magi PROPERTIES TIMEOUT 600
      PASS_REGULAR_EXPRESSION "train-magi: same seed, same files")
    if(WONDER_WITH_MPI AND MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
      add_test(NAME cli/train_mpi COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tests/train_mpi.sh"
        $<TARGET_FILE:wonder_cli> train-mpi "${MPIEXEC_EXECUTABLE}")
      set_tests_properties(cli/train_mpi PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE
        PASS_REGULAR_EXPRESSION "P = 1, 2, 3: the same model and sample files")
    endif()
    add_test(NAME cli/recall_tiny COMMAND wonder_cli recall --model train-tiny/world.wnn
      --models /nonexistent --splits validation --scenes 1 --states 1 --uavs 4 --warmup 5
      --steps 5 -q --out recall-tiny)
    set_tests_properties(cli/recall_tiny PROPERTIES FIXTURES_REQUIRED tiny_model TIMEOUT 600
      PASS_REGULAR_EXPRESSION "\\| validation \\| JEPA \\| 3 \\|")
  endif()
endif()
