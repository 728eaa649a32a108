# cli/resume_models: a sweep's manifest names the digests of the model files its own methods
# load, and only those. Adding another method's file to the models folder leaves a finished
# sweep resumable; changing the file its method loads makes --resume refuse by name; a manifest
# of an older build, which named every file of the folder, still resumes while its files are
# unchanged.
# Usage: cmake -DWONDER=<wonder binary> -DMODELS=<shipped models folder> -DOUT=<directory>
#        -P resume_models.cmake
file(REMOVE_RECURSE "${OUT}")
file(MAKE_DIRECTORY "${OUT}/models")
file(COPY "${MODELS}/wonder.wnn" DESTINATION "${OUT}/models")
set(sweep eval --methods stacca-learned --scenes 1 --seeds 0 --size 200 --cell 5 --uavs 4
  --warmup 3 --steps 5 --threads 1 --models "${OUT}/models" -q --out "${OUT}/sweep")

function(run expect_rc)
  execute_process(COMMAND "${WONDER}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
    ERROR_VARIABLE err)
  if(expect_rc EQUAL 0 AND NOT rc EQUAL 0)
    message(FATAL_ERROR "wonder ${ARGN} failed (${rc}):\n${out}\n${err}")
  endif()
  if(NOT expect_rc EQUAL 0 AND rc EQUAL 0)
    message(FATAL_ERROR "wonder ${ARGN} succeeded, expected a refusal:\n${out}\n${err}")
  endif()
  set(err "${err}" PARENT_SCOPE)
endfunction()

run(0 ${sweep})
file(READ "${OUT}/sweep/sweep.json" manifest)
string(JSON models GET "${manifest}" sweep models)
string(JSON count LENGTH "${models}")
string(JSON digest GET "${models}" wonder)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "the manifest names ${count} model files, not stacca-learned's one: ${models}")
endif()

# Another method's files in the folder: the sweep is the same sweep.
foreach(f mappo.wnn magi.wnn wonder-dr.wnn)
  file(COPY "${MODELS}/${f}" DESTINATION "${OUT}/models")
endforeach()
run(0 ${sweep} --resume)

# A manifest as older builds wrote it (every file of the folder) resumes too.
string(JSON manifest SET "${manifest}" sweep models dr "\"0123456789abcdef\"")
file(WRITE "${OUT}/sweep/sweep.json" "${manifest}")
run(0 ${sweep} --resume)

# The file the method loads has changed: refused, naming what differs.
file(COPY "${MODELS}/wonder-stage2.wnn" DESTINATION "${OUT}/alt")
file(RENAME "${OUT}/alt/wonder-stage2.wnn" "${OUT}/models/wonder.wnn")
run(1 ${sweep} --resume)
if(NOT err MATCHES "holds another sweep \\(models differs\\)")
  message(FATAL_ERROR "--resume with another wonder.wnn did not name the models: ${err}")
endif()
message(STATUS "resume_models: only the sweep's own model files count (digest ${digest})")
