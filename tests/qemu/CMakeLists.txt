# Firmware in the loop: the lockstep firmware under QEMU against the host's
# plant and core (docs/firmware.md, "Firmware in the loop"). These tests need
# qemu-system-arm and the qemu preset's images (tools/test-all.sh builds
# both). They are never skipped: without QEMU or an image they FAIL and say
# what is missing (run_test.sh), so CI cannot pass without running them. A
# developer without QEMU leaves them out explicitly: ctest -LE qemu.
# Label: qemu.
set(hmcl_qemu_firmware ${HMCL_QEMU_IMAGE})
get_filename_component(hmcl_qemu_images ${HMCL_QEMU_IMAGE} DIRECTORY)
set(hmcl_qemu_unit_tests ${hmcl_qemu_images}/hmcl_qemu_unit_tests.elf)
set(work ${CMAKE_CURRENT_BINARY_DIR}/runs)
set(sim $<TARGET_FILE:hmcl-sim>)
set(replay $<TARGET_FILE:hmcl-replay>)
set(run_test ${CMAKE_CURRENT_SOURCE_DIR}/run_test.sh)
set(compare ${CMAKE_CURRENT_SOURCE_DIR}/compare_summaries.py)
set(check_replay ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py)
file(MAKE_DIRECTORY ${work})
if(NOT EXISTS ${hmcl_qemu_firmware})
  message(STATUS "tests/qemu: ${hmcl_qemu_firmware} does not exist (yet): the qemu tests FAIL until the "
                 "qemu preset is built (cmake --preset qemu && cmake --build --preset qemu)")
endif()

# The lockstep runs use the board's default link, the semihosting FIFOs
# (docs/firmware.md, "The link"); the UART link has a run of its own below,
# and both links take the floods.
#
# One 60 s lockstep run of pv (60 000 periods) gives the log and the summary
# the checks below read; the host runs to compare with are fast. Each run
# deletes its outputs first (--fresh) and each check requires the fixtures
# of the runs it reads: when a run fails, ctest does not run the checks on
# it and reports them as failed ("Not Run", failed dependencies), so no
# output left over from an earlier run is ever checked.
add_test(NAME qemu_lockstep_pv_60s_run
  COMMAND ${run_test} --qemu --fresh ${work}/pv-qemu.log --fresh ${work}/pv-qemu.json ${hmcl_qemu_firmware}
          -- ${sim} --scenario pv --duration 60 --target qemu --image ${hmcl_qemu_firmware}
          --log ${work}/pv-qemu.log --summary ${work}/pv-qemu.json --quiet)
set_tests_properties(qemu_lockstep_pv_60s_run PROPERTIES FIXTURES_SETUP qemu_pv_run TIMEOUT 600)
add_test(NAME host_float_pv_60s_run
  COMMAND ${run_test} --fresh ${work}/pv-host-float.log --fresh ${work}/pv-host-float.json
          -- ${sim} --scenario pv --duration 60 --set core_scalar=float --log ${work}/pv-host-float.log
          --summary ${work}/pv-host-float.json --quiet)
add_test(NAME host_double_pv_60s_run
  COMMAND ${run_test} --fresh ${work}/pv-host-double.json
          -- ${sim} --scenario pv --duration 60 --summary ${work}/pv-host-double.json --quiet)
set_tests_properties(host_float_pv_60s_run PROPERTIES FIXTURES_SETUP host_float_pv_run)
set_tests_properties(host_double_pv_60s_run PROPERTIES FIXTURES_SETUP host_double_pv_run)

# THE host ≡ target check. Bit for bit: every one of the 60 000 valve frames
# QEMU computed equals the host float core's for the same sensor frames
# (hmcl-replay --check, exit 0, and its --summary's counts), and the log is
# QEMU's: its Hello says board qemu-mps2-an500, decoded by check_replay.py
# itself and by hmcl-replay. (That the replay names a flipped bit, a bad
# frame or a cut-off log is tests/sim's job.)
add_test(NAME qemu_lockstep_pv_60s_bit_exact
  COMMAND ${run_test} ${work}/pv-qemu.log
          -- python3 ${check_replay} ${replay} ${work}/pv-qemu.log --board qemu-mps2-an500 --periods 60000)
set_tests_properties(qemu_lockstep_pv_60s_bit_exact PROPERTIES FIXTURES_REQUIRED qemu_pv_run)

# POSITIVE CONTROL, not the host ≡ target check: a host run's float-core log
# replayed through the same float core. It only shows that the replay check
# above can pass on a log this build wrote (a host log holds the frames of the
# firmware's Application run on the host fakes); it says nothing about the
# target's build. The host ≡ target check is qemu_lockstep_pv_60s_bit_exact.
add_test(NAME positive_control_host_float_log_replays_through_the_same_core
  COMMAND ${run_test} ${work}/pv-host-float.log
          -- python3 ${check_replay} ${replay} ${work}/pv-host-float.log --board host-simulation --periods 60000)
set_tests_properties(positive_control_host_float_log_replays_through_the_same_core PROPERTIES
  FIXTURES_REQUIRED host_float_pv_run)

# The same summary as the host run with the float core (the QEMU summary must
# say its target was board 2, QEMU, in lockstep); and the comparison is shown
# to see a difference (the double core's run).
add_test(NAME qemu_lockstep_pv_summary_equals_host_float_core
  COMMAND ${run_test} ${work}/pv-qemu.json ${work}/pv-host-float.json
          -- python3 ${compare} ${work}/pv-qemu.json ${work}/pv-host-float.json --a-from-board-id=2)
add_test(NAME qemu_lockstep_summary_comparison_sees_the_double_core
  COMMAND ${run_test} ${work}/pv-qemu.json ${work}/pv-host-double.json
          -- python3 ${compare} ${work}/pv-qemu.json ${work}/pv-host-double.json --a-from-board-id=2
          --expect-different)
set_tests_properties(qemu_lockstep_pv_summary_equals_host_float_core qemu_lockstep_summary_comparison_sees_the_double_core
  PROPERTIES FIXTURES_REQUIRED "qemu_pv_run;host_float_pv_run;host_double_pv_run")

# A short lockstep run of pv with SETTINGS under QEMU and its host float-core
# twin; the log must replay bit for bit over PERIODS (plus REPLAY_CHECKS, the
# replay's extra counts) and the two summaries must be equal.
function(hmcl_qemu_lockstep_case name periods)
  cmake_parse_arguments(PARSE_ARGV 2 case "" "SCENARIO" "SETTINGS;REPLAY_CHECKS")
  if(NOT case_SCENARIO)
    set(case_SCENARIO pv)
  endif()
  add_test(NAME qemu_lockstep_${name}_run
    COMMAND ${run_test} --qemu --fresh ${work}/${name}-qemu.log --fresh ${work}/${name}-qemu.json
            ${hmcl_qemu_firmware}
            -- ${sim} --scenario ${case_SCENARIO} ${case_SETTINGS} --target qemu --image ${hmcl_qemu_firmware}
            --log ${work}/${name}-qemu.log --summary ${work}/${name}-qemu.json --quiet)
  set_tests_properties(qemu_lockstep_${name}_run PROPERTIES FIXTURES_SETUP qemu_${name}_run TIMEOUT 600)
  add_test(NAME host_float_${name}_run
    COMMAND ${run_test} --fresh ${work}/${name}-host-float.json
            -- ${sim} --scenario ${case_SCENARIO} ${case_SETTINGS} --set core_scalar=float
            --summary ${work}/${name}-host-float.json --quiet)
  set_tests_properties(host_float_${name}_run PROPERTIES FIXTURES_SETUP host_float_${name}_run)
  add_test(NAME qemu_lockstep_${name}_bit_exact
    COMMAND ${run_test} ${work}/${name}-qemu.log
            -- python3 ${check_replay} ${replay} ${work}/${name}-qemu.log --board qemu-mps2-an500 --periods ${periods}
            ${case_REPLAY_CHECKS})
  set_tests_properties(qemu_lockstep_${name}_bit_exact PROPERTIES FIXTURES_REQUIRED qemu_${name}_run)
  add_test(NAME qemu_lockstep_${name}_summary_equals_host_float_core
    COMMAND ${run_test} ${work}/${name}-qemu.json ${work}/${name}-host-float.json
            -- python3 ${compare} ${work}/${name}-qemu.json ${work}/${name}-host-float.json --a-from-board-id=2)
  set_tests_properties(qemu_lockstep_${name}_summary_equals_host_float_core PROPERTIES
    FIXTURES_REQUIRED "qemu_${name}_run;host_float_${name}_run")
endfunction()

# The transducer calibration on the firmware (docs/control.md §9): a short pv
# run after the calibration command, with offsets and spans on every channel;
# every valve frame and the CalibrationReport equal the host float core's
# (the lockstep compares each), the log replays bit for bit (the replay
# compares the report too), and the summary — the calibration's findings
# with it — equals the host float run's.
hmcl_qemu_lockstep_case(calibration 15500
  SETTINGS --set calibration.run=true --set "sensors.bias_mmhg=[0.5,-1,1.5,-2,2,0.7,-0.4]"
           --set "sensors.span_error_percent=[0.3,-0.8,1,0.2,-1,0.6,-0.5]" --duration 2 --set summary_beats=1
  REPLAY_CHECKS --calibration-reports 1)

# The physiological beat on the firmware (docs/control.md §5): a 10 s run at
# 70 bpm with reference.shape physiological — its isovolumic pressure ramps
# and early-peaking ejection — replays bit for bit, and its summary (the
# waveform figures with it) equals the host float run's.
hmcl_qemu_lockstep_case(physiological 10000
  SETTINGS --set reference.shape=physiological --set heart_rate_bpm=70 --duration 10)

# The UART link (--qemu-link uart): 3 s of pv (the filter's start, three
# beats; a byte per interrupt is ≈ 30 times slower than the FIFOs), bit for
# bit with the host float core like the 60 s run on the default link.
add_test(NAME qemu_lockstep_uart_pv_3s_run
  COMMAND ${run_test} --qemu --fresh ${work}/pv-qemu-uart.log ${hmcl_qemu_firmware}
          -- ${sim} --scenario pv --duration 3 --set summary_beats=1 --target qemu --qemu-link uart
          --image ${hmcl_qemu_firmware} --log ${work}/pv-qemu-uart.log --quiet)
set_tests_properties(qemu_lockstep_uart_pv_3s_run PROPERTIES FIXTURES_SETUP qemu_uart_pv_run TIMEOUT 600)
add_test(NAME qemu_lockstep_uart_pv_3s_bit_exact
  COMMAND ${run_test} ${work}/pv-qemu-uart.log
          -- python3 ${check_replay} ${replay} ${work}/pv-qemu-uart.log --board qemu-mps2-an500 --periods 3000)
set_tests_properties(qemu_lockstep_uart_pv_3s_bit_exact PROPERTIES FIXTURES_REQUIRED qemu_uart_pv_run)
# The same 3 s on the default link writes the same log, byte for byte: the
# same frames, the same instruction counts in them (the link is outside the
# timed step).
add_test(NAME qemu_lockstep_semihosting_pv_3s_run
  COMMAND ${run_test} --qemu --fresh ${work}/pv-qemu-semihosting-3s.log ${hmcl_qemu_firmware}
          -- ${sim} --scenario pv --duration 3 --set summary_beats=1 --target qemu --qemu-link semihosting
          --image ${hmcl_qemu_firmware} --log ${work}/pv-qemu-semihosting-3s.log --quiet)
set_tests_properties(qemu_lockstep_semihosting_pv_3s_run PROPERTIES FIXTURES_SETUP qemu_semihosting_3s_run TIMEOUT 600)
add_test(NAME qemu_lockstep_both_links_write_the_same_log
  COMMAND ${run_test} ${work}/pv-qemu-uart.log ${work}/pv-qemu-semihosting-3s.log
          -- ${CMAKE_COMMAND} -E compare_files ${work}/pv-qemu-uart.log ${work}/pv-qemu-semihosting-3s.log)
set_tests_properties(qemu_lockstep_both_links_write_the_same_log PROPERTIES
  FIXTURES_REQUIRED "qemu_uart_pv_run;qemu_semihosting_3s_run")
# The cushion charge on the firmware (set_ao_cushion_mmhg, docs/control.md §10):
# the hypertensive preset with its AO cushion at 70 mmHg and the command that
# brings it to the preset's 96.91 at t = 1 s — bit for bit the host float core's.
hmcl_qemu_lockstep_case(cushion_charge 10000 SCENARIO hypertensive-70
  SETTINGS --duration 10 --set initial.ao_gas_mmhg=70
           --set "events=[{\"t_s\": 1, \"command\": \"set_ao_cushion_mmhg\", \"value\": 96.91}]")

# Each failure must end with exit status 3 and its message; the script's
# `timeout` is only a hang guard (it fails with "hung"), never a speed check.
foreach(failure IN ITEMS qemu_missing image_missing no_hello exits_before_hello dies_mid_run
                         exits_before_hello_on_uart dies_mid_run_on_uart)
  add_test(NAME qemu_lockstep_fails_clearly_when_${failure}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_failure_cases.sh ${failure} ${sim} ${hmcl_qemu_firmware}
            ${hmcl_qemu_unit_tests} ${work})
  set_tests_properties(qemu_lockstep_fails_clearly_when_${failure} PROPERTIES TIMEOUT 300)
endforeach()

# Floods of frames sent back to back (docs/formats.md, "Flow control and
# accounting"): every reply delivered or counted, no step lost, sequence gaps
# equal to the counted drops. 600 frames is the issue's flood; 10 000 the
# longer one.
find_package(Threads REQUIRED)
add_executable(hmcl-link-flood link_flood.cpp)
target_link_libraries(hmcl-link-flood PRIVATE hmcl::sim hmcl::core Threads::Threads)
foreach(link IN ITEMS semihosting uart)
  foreach(frames IN ITEMS 600 10000)
    add_test(NAME qemu_link_flood_${link}_${frames}_frames
      COMMAND ${run_test} --qemu ${hmcl_qemu_firmware}
              -- $<TARGET_FILE:hmcl-link-flood> ${hmcl_qemu_firmware} ${frames} ${link})
    set_tests_properties(qemu_link_flood_${link}_${frames}_frames PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "PASS")
  endforeach()
endforeach()

# Issue 21 on the emulated board (docs/safety.md, "Faults injected outside
# the simulated bench"): every sensors.enabled_mask 0..127 uploaded, each
# refused one with the blob error, field and index the protections' channels
# give and the configuration in effect unchanged, 0x7F applied; then on each
# channel the code at its limit (nothing), the first above it and the top
# rail (overpressure or supply_overpressure in that period, the safe state),
# clear_faults refused until max_missing_steps good samples.
add_executable(hmcl-board-protections board_protections.cpp)
target_link_libraries(hmcl-board-protections PRIVATE GTest::gtest hmcl::sim hmcl::core)
foreach(check IN ITEMS EveryEnabledMask LimitsOnEveryChannel)
  add_test(NAME qemu_board_protections_${check}
    COMMAND ${run_test} --qemu ${hmcl_qemu_firmware}
            -- $<TARGET_FILE:hmcl-board-protections> --gtest_filter=BoardProtections.${check} ${hmcl_qemu_firmware})
  set_tests_properties(qemu_board_protections_${check} PROPERTIES TIMEOUT 300)
endforeach()

# The fault matrix's rows that are the emulated board's (late steps by its
# test hook, docs/safety.md): the host's matrix test again, on QEMU, those
# rows only (tests/sim/test_fault_matrix.cpp, HMCL_FAULT_MATRIX_ON_QEMU).
add_test(NAME qemu_fault_matrix_rows_of_the_emulated_board
  COMMAND ${run_test} --qemu ${hmcl_qemu_firmware}
          -- env HMCL_FAULT_MATRIX_ON_QEMU=1 HMCL_QEMU_IMAGE=${hmcl_qemu_firmware}
             $<TARGET_FILE:hmcl_sim_tests> --gtest_filter=FaultMatrix.*)
set_tests_properties(qemu_fault_matrix_rows_of_the_emulated_board PROPERTIES TIMEOUT 600)

get_property(hmcl_qemu_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${hmcl_qemu_tests} PROPERTIES LABELS qemu)
