# Writes OUT, a C header defining KC_GIT_REVISION (sim/io/provenance.h): the short commit of
# the source tree SRC, with "-dirty" when tracked files differ from it, or "unknown" when SRC
# is not the top of a git checkout or GIT (the git program) is empty. Run at every build
# (CMakeLists.txt, kc_git_revision); OUT is rewritten only when the text changed.
set(rev unknown)
if(GIT)
  # SRC must be the top of its own checkout (sources unpacked inside another repository
  # are not that repository's commit)
  execute_process(COMMAND ${GIT} -C ${SRC} rev-parse --show-toplevel OUTPUT_VARIABLE top
                  RESULT_VARIABLE rc ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(rc EQUAL 0)
    get_filename_component(top "${top}" REALPATH)
    get_filename_component(src "${SRC}" REALPATH)
  endif()
  execute_process(COMMAND ${GIT} -C ${SRC} rev-parse --short=12 HEAD OUTPUT_VARIABLE head
                  RESULT_VARIABLE rc ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(rc EQUAL 0 AND head AND top STREQUAL src)
    set(rev ${head})
    execute_process(COMMAND ${GIT} -C ${SRC} status --porcelain --untracked-files=no
                    OUTPUT_VARIABLE changes RESULT_VARIABLE rc ERROR_QUIET)
    if(rc EQUAL 0 AND changes)
      set(rev ${head}-dirty)
    endif()
  endif()
endif()
file(WRITE ${OUT}.tmp "#define KC_GIT_REVISION \"${rev}\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
file(REMOVE ${OUT}.tmp)
