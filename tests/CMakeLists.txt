find_package(GTest REQUIRED)
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cc)
add_executable(unit_tests ${UNIT_TEST_SOURCES})
target_link_libraries(unit_tests geompm_core GTest::gtest GTest::gtest_main)
deal_ii_setup_target(unit_tests)
target_compile_definitions(unit_tests PRIVATE GEOMPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                              GEOMPM_BINARY="$<TARGET_FILE:geompm>")
add_dependencies(unit_tests geompm)
include(GoogleTest)
gtest_discover_tests(unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# What verification/run --resume reuses (a changed comment or a raised
# stability guard keeps a finished run; another entry does not)
add_test(NAME vlib_resume
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/verification/test_vlib.py $<TARGET_FILE:geompm>)
set_tests_properties(vlib_resume PROPERTIES LABELS unit TIMEOUT 120)
# verification/report's table of the full runs kept in verification/archive
add_test(NAME vlib_report
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/verification/test_report.py)
set_tests_properties(vlib_report PROPERTIES LABELS unit TIMEOUT 60)

# Coarse variants of the verification cases (minutes in all).
foreach(case bar_vibration stress_long two_disks objectivity geostatic
             tbar_smooth tbar_rough tbar_penalty stress_ppc
             block_runout strip_footing wedge pipe_nc tbar_rate tbar_softening
             stress_incompressible runout_rotated runout_physical runout_softening
             runout_centrifuge
             stress_cfl pipe_drag stress_impact slide_impact strip_footing_fe tbar_smooth_fe
             tbar_rough_fe tbar_rate_fe tbar_softening_fe wedge_fe pipe_nc_fe)
  add_test(NAME verification_quick.${case}
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/verification/run --quick ${case}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(verification_quick.${case} PROPERTIES LABELS verification-quick
                       ENVIRONMENT "GEOMPM_BIN=$<TARGET_FILE:geompm>" TIMEOUT 900)
  add_test(NAME verification.${case}
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/verification/run ${case}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(verification.${case} PROPERTIES LABELS verification
                       ENVIRONMENT "GEOMPM_BIN=$<TARGET_FILE:geompm>" TIMEOUT 7200)
endforeach()

# The strength-law T-bars' full cases run longer than the others on 2 cores
# (measured: tbar_rate 13 206 s with its window check and half-rate runs,
# tbar_softening_fe 6473 s, tbar_softening_d40 12 857 s; tbar_softening at
# D/80 five runs of 2.4-3.3 h, 14.0 h in all); tbar_softening_d40 is full only
# (tbar_softening's quick variant is its CI check)
set_tests_properties(verification.tbar_rate PROPERTIES TIMEOUT 21600)
set_tests_properties(verification.tbar_softening PROPERTIES TIMEOUT 57600)
set_tests_properties(verification.tbar_softening_fe PROPERTIES TIMEOUT 14400)
add_test(NAME verification.tbar_softening_d40
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/verification/run tbar_softening_d40
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(verification.tbar_softening_d40 PROPERTIES LABELS verification
                     ENVIRONMENT "GEOMPM_BIN=$<TARGET_FILE:geompm>" TIMEOUT 21600)

