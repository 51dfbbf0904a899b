# Tests run under ctest with labels: unit, verification (against analytic / published / reference
# solutions), stress (the stress suite's short version), slow (long; excluded from the default run,
# see scripts/test).
find_package(GTest REQUIRED)
include(GoogleTest)

# meltsim_add_test(NAME n LABEL unit|verification|slow SOURCES a.cpp ... LIBS ... [WHOLE])
# Each gtest case becomes its own ctest test, unless WHOLE: then the executable is one ctest test
# (for suites that share an expensive fixture, such as a generated geometry).
function(meltsim_add_test)
  cmake_parse_arguments(T "WHOLE" "NAME;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MELTSIM_BINARY="$<TARGET_FILE:meltsim>")
  if(T_WHOLE)
    add_test(NAME ${T_NAME} COMMAND ${T_NAME})
    set_tests_properties(${T_NAME} PROPERTIES LABELS ${T_LABEL})
  else()
    gtest_discover_tests(${T_NAME} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(stress)
