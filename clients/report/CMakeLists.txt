# modeshaper-report: figures and an HTML page from any result (Python + Debian's
# python3-matplotlib). Nothing to compile: installed beside the CLI's helpers and tested
# through ctest against the CLI of this build.
set(MODESHAPER_REPORT_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python interpreter with matplotlib and numpy for modeshaper-report")

install(PROGRAMS modeshaper-report DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/modeshaper)
install(DIRECTORY modeshaper_report DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/modeshaper
  PATTERN __pycache__ EXCLUDE)

if(MODESHAPER_BUILD_TESTS)
  add_test(NAME report_tests
    COMMAND ${MODESHAPER_REPORT_PYTHON} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(report_tests PROPERTIES
    ENVIRONMENT "MODESHAPER_CLI=$<TARGET_FILE:modeshaper_cli>;MPLBACKEND=Agg"
    TIMEOUT 1800)
endif()
