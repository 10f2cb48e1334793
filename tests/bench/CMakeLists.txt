# bench/report: the docs' generated figures against the committed results (docs/report/*.json), and the
# checks themselves against deliberately edited copies of the docs. Needs only python3 (no plots drawn).
find_program(POVSTREAM_REPORT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME report.docs_match_results
         COMMAND ${POVSTREAM_REPORT_PYTHON} ${PROJECT_SOURCE_DIR}/bench/report/report.py check)
add_test(NAME report.no_hand_typed_figures
         COMMAND ${POVSTREAM_REPORT_PYTHON} ${PROJECT_SOURCE_DIR}/bench/report/report.py lint)
add_test(NAME report.catches_edits
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_catches_edits.sh ${POVSTREAM_REPORT_PYTHON} ${PROJECT_SOURCE_DIR})
add_test(NAME report.quick_results_apart
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_quick_apart.sh ${POVSTREAM_REPORT_PYTHON} ${PROJECT_SOURCE_DIR})
add_test(NAME report.compare_runs
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_compare.sh ${POVSTREAM_REPORT_PYTHON} ${PROJECT_SOURCE_DIR})
