# Each tool owns its folder; a folder that does not exist yet is skipped.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/example/CMakeLists.txt")
  add_subdirectory(example)
endif()
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/eval/CMakeLists.txt")
  add_subdirectory(eval)
endif()
