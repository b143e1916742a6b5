# The prepared GPU check (README.md here) runs on a machine with a GPU, never in CI. CI only checks
# that its scripts parse (bash -n), pass shellcheck where Debian's is installed, and that the check
# refuses a missing bundle with exit 2 and a message.
find_program(BASH_PROGRAM bash REQUIRED)
find_program(SHELLCHECK_PROGRAM shellcheck)
foreach(script make-bundle device-check)
  add_test(NAME GpuScriptSyntax.${script}
           COMMAND ${BASH_PROGRAM} -n ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  set_tests_properties(GpuScriptSyntax.${script} PROPERTIES LABELS "unit;static" TIMEOUT 30)
  if(SHELLCHECK_PROGRAM)
    add_test(NAME GpuScriptShellcheck.${script}
             COMMAND ${SHELLCHECK_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
    set_tests_properties(GpuScriptShellcheck.${script} PROPERTIES LABELS "unit;static" TIMEOUT 60)
  endif()
endforeach()
add_test(NAME GpuCheckWithoutBundle
         COMMAND ${BASH_PROGRAM} -c [=[out=$(bash "$0" "$1" 2>&1); rc=$?; echo "exit $rc: $out"; [ $rc -eq 2 ] && [[ $out == "device-check: no bundle at "* ]]]=]
                 ${CMAKE_CURRENT_SOURCE_DIR}/device-check.sh ${CMAKE_CURRENT_BINARY_DIR}/no-bundle)
set_tests_properties(GpuCheckWithoutBundle PROPERTIES LABELS "unit;static" TIMEOUT 30)
