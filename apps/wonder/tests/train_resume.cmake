# cli/train_resumes: `wonder train` interrupted after stage 2 and run again gives the same model
# file, byte for byte, as the run that was not interrupted. Removing wonder.wnn (and the fresh
# stage-3 labels) is what an interruption during stage 3 leaves behind: stage 1 and stage 2 are
# reused from their files, stage 3 is redone from them.
# Usage: cmake -DWONDER=<wonder binary> -DOUT=<directory> -P train_resume.cmake
set(args train --train-scenes 1 --val-scenes 1 --uavs 4 --warmup 5 --steps 5 --epochs 2
  --latent 8 --hidden 16 --ppo-updates 1 --ppo-episodes 1 --alternations 1 --fresh-episodes 1
  --refine-epochs 1 --jobs 2 -q --out "${OUT}")
file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND "${WONDER}" ${args} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "first run failed (${rc})")
endif()
file(COPY_FILE "${OUT}/wonder.wnn" "${OUT}/uninterrupted.wnn")
file(REMOVE "${OUT}/wonder.wnn")
file(GLOB fresh "${OUT}/samples/fresh*")
file(REMOVE ${fresh})
execute_process(COMMAND "${WONDER}" ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resumed run failed (${rc})")
endif()
foreach(stage "stage 1: reusing" "stage 2: reusing")
  string(FIND "${out}" "${stage}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the resumed run did not say '${stage}':\n${out}")
  endif()
endforeach()
file(SHA256 "${OUT}/uninterrupted.wnn" a)
file(SHA256 "${OUT}/wonder.wnn" b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "resumed wonder.wnn differs from the uninterrupted one")
endif()
message(STATUS "resumed run gave the same wonder.wnn (${a})")
