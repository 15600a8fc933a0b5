# CMake snippet: include(@{prefix}.cmake) from your CMakeLists.txt, then
#   target_link_libraries(your_firmware PRIVATE @{prefix})
add_library(@{prefix} STATIC ${CMAKE_CURRENT_LIST_DIR}/@{prefix}.c)
target_include_directories(@{prefix} PUBLIC ${CMAKE_CURRENT_LIST_DIR})
set_target_properties(@{prefix} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
# The flags the numbers depend on (C99, no fused multiply-add, no fast-math): target options
# come after CMAKE_C_FLAGS on the command line, so they hold whatever CMAKE_C_FLAGS says.
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(@{prefix} PRIVATE @{semantic_flags})
endif()
find_library(@{prefix}_LIBM m)
if(@{prefix}_LIBM)
  target_link_libraries(@{prefix} PUBLIC ${@{prefix}_LIBM})
endif()
