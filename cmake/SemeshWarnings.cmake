# Warnings for semesh's own targets only (third-party headers are included as SYSTEM).
function(semesh_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local -Wno-psabi)
endfunction()
