# Run at every build (cmake -P, from the diffeocert_revision target): writes
# OUT with the source revision certificates record, `git describe --always
# --dirty --tags` of SOURCE_DIR now, not when CMake configured the build (a
# rebuild after a commit or an edit must not stamp the old revision). The
# file is rewritten only when its text changes, so only its one includer
# recompiles, and only then.
set(revision "unknown")
if(GIT AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT}" describe --always --dirty --tags
                  WORKING_DIRECTORY "${SOURCE_DIR}" OUTPUT_VARIABLE out RESULT_VARIABLE result
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(result EQUAL 0 AND out)
    set(revision "${out}")
  endif()
endif()
set(text "#pragma once\n// `git describe --always --dirty --tags` when the binary was built, else \"unknown\".\n#define DIFFEOCERT_REVISION \"${revision}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
