# embody_mocap: motion capture as ground truth and as tracked devices. Reads BVH (text, a stream, a
# file or a folder of clips) and derives the compared joints and the headset and controller poses
# in metres. GLM and the C++ standard library only; never the solver (core/README.md).
add_library(embody_mocap STATIC
  src/bvh.cpp
  src/capture.cpp
  src/contacts.cpp)
add_library(embody::mocap ALIAS embody_mocap)
target_include_directories(embody_mocap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_mocap PUBLIC glm::glm PRIVATE embody_options)
target_compile_features(embody_mocap PUBLIC cxx_std_20)
