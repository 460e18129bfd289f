# Run at build time (the ploss_git_revision target): writes OUT, the definition of
# ploss::kGitRevision, from `git describe --always --dirty` of SOURCE_DIR, and touches it only
# when the revision changed, so that a commit after the configure step is what the binary reports
# and an unchanged one rebuilds nothing.
set(_rev unknown)
if(GIT_EXECUTABLE)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty WORKING_DIRECTORY ${SOURCE_DIR}
    OUTPUT_VARIABLE _out OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _out)
    set(_rev ${_out})
  endif()
endif()
set(_text "// Generated at build time by cmake/GitRevision.cmake.\n#include \"ploss/core/version.hpp\"\nnamespace ploss {\nconst char* const kGitRevision = \"${_rev}\";\n}  // namespace ploss\n")
if(EXISTS ${OUT})
  file(READ ${OUT} _old)
endif()
if(NOT "${_old}" STREQUAL "${_text}")
  file(WRITE ${OUT} "${_text}")
endif()
