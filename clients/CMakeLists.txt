# The C++ clients; each folder owns its CMakeLists.txt and is skipped until it exists.
foreach(part cpp replay loadgen hid-bridge)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt")
    add_subdirectory(${part})
  endif()
endforeach()
