# embody_motion_db: the match gait's database built from captured clips (docs/motion-matching.md):
# core's features and builder over core/mocap's captures. Start-up code for the server and the
# tools; GLM and the standard library only, like both of its parts.
add_library(embody_motion_db STATIC src/capture_database.cpp)
add_library(embody::motion_db ALIAS embody_motion_db)
target_include_directories(embody_motion_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_motion_db PUBLIC embody_core embody_mocap PRIVATE embody_options)
target_compile_features(embody_motion_db PUBLIC cxx_std_20)
