# vild_set_warnings(target): warnings for our own targets only (never global)
function(vild_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
    -Wimplicit-fallthrough)
  if(VILD_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
