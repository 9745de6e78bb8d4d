# Writes generated/version.hpp with the current commit; run at every build (not only at configure
# time) so that results never carry a stale commit. configure_file leaves the file untouched when
# nothing changed, so nothing recompiles then. A tree with uncommitted changes gets "-dirty".
execute_process(COMMAND git describe --always --abbrev=12 --dirty --exclude "*" WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE CULSM_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CULSM_GIT_COMMIT)
  set(CULSM_GIT_COMMIT "unknown")
endif()
configure_file(${SOURCE_DIR}/src/version.hpp.in ${OUTPUT} @ONLY)
