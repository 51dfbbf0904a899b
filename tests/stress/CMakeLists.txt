# The stability stress suite (cases.json, one driver): the short version in the default tests (label
# stress: not in the sanitizer presets, whose tests run the same code), the long one labelled slow
# (scripts/stress runs it and writes docs/stress-table.md). Its own main writes the table, so these
# link GTest::gtest, not gtest_main.
foreach(version short long)
  add_executable(stress_${version} test_stress.cpp)
  target_link_libraries(stress_${version} PRIVATE nlohmann_json::nlohmann_json GTest::gtest)
  target_compile_definitions(stress_${version} PRIVATE
    MELTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MELTSIM_BINARY="$<TARGET_FILE:meltsim>")
endforeach()
target_compile_definitions(stress_long PRIVATE MELTSIM_STRESS_LONG)
gtest_discover_tests(stress_short PROPERTIES LABELS stress DISCOVERY_TIMEOUT 60)
gtest_discover_tests(stress_long TEST_PREFIX "Long" PROPERTIES LABELS slow DISCOVERY_TIMEOUT 60)
