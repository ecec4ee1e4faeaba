add_executable(modeshaper_cli main.cc summary.cc)
set_target_properties(modeshaper_cli PROPERTIES OUTPUT_NAME modeshaper)
target_link_libraries(modeshaper_cli PRIVATE modeshaper modeshaper_warnings)
install(TARGETS modeshaper_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
