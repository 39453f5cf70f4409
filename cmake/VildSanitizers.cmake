# VILD_SANITIZE=address,undefined (or thread) instruments every target of the project
if(VILD_SANITIZE)
  message(STATUS "vild: sanitizers ${VILD_SANITIZE}")
  add_compile_options(-fsanitize=${VILD_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${VILD_SANITIZE})
endif()
