add_executable(modeshaper_cli main.cc read_input.cc remote.cc report_command.cc summary.cc)
set_target_properties(modeshaper_cli PROPERTIES OUTPUT_NAME modeshaper)
target_link_libraries(modeshaper_cli PRIVATE modeshaper modeshaper_sdk modeshaper_warnings)
target_compile_definitions(modeshaper_cli PRIVATE
  MODESHAPER_REPORT_SOURCE_TOOL="${PROJECT_SOURCE_DIR}/clients/report/modeshaper-report")
install(TARGETS modeshaper_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
