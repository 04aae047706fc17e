# docs/PROGRAMS.md is the programs' --help output: regenerated and compared on every run.
add_test(NAME docs_program_reference_is_current
         COMMAND sh -c "${PROJECT_SOURCE_DIR}/scripts/program_reference.sh $<TARGET_FILE_DIR:hgpd> > ${CMAKE_CURRENT_BINARY_DIR}/PROGRAMS.md && diff -u ${PROJECT_SOURCE_DIR}/docs/PROGRAMS.md ${CMAKE_CURRENT_BINARY_DIR}/PROGRAMS.md || { echo 'docs/PROGRAMS.md is out of date: scripts/program_reference.sh build/bin > docs/PROGRAMS.md'; exit 1; }")
