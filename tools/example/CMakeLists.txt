# embody-example: a scripted walk through the solver, printing foot events. The newcomer's first read.
add_executable(embody-example main.cpp)
target_link_libraries(embody-example PRIVATE embody_core embody_options)
