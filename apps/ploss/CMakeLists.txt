find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_executable(ploss_cli main.cpp run.cpp decide.cpp plan.cpp episode.cpp outputs.cpp plot.cpp ranks.cpp interrupt.cpp
  resume.cpp)
set_target_properties(ploss_cli PROPERTIES OUTPUT_NAME ploss RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
target_compile_definitions(ploss_cli PRIVATE PLOSS_SOURCE_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/ploss_plot.py")
target_link_libraries(ploss_cli PRIVATE ploss::ploss CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
                                        OpenMP::OpenMP_CXX ploss_warnings)
if(PLOSS_WITH_MPI)
  target_link_libraries(ploss_cli PRIVATE ploss::mpi)
  target_compile_definitions(ploss_cli PRIVATE PLOSS_WITH_MPI=1)
endif()
if(PLOSS_INSTALL)
  install(TARGETS ploss_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # `ploss plot`'s script and the package of figures beside it, which it imports.
  install(PROGRAMS "${PROJECT_SOURCE_DIR}/scripts/ploss_plot.py" DESTINATION ${CMAKE_INSTALL_DATADIR}/ploss)
  install(DIRECTORY "${PROJECT_SOURCE_DIR}/scripts/ploss_figures" DESTINATION ${CMAKE_INSTALL_DATADIR}/ploss
          FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
endif()
