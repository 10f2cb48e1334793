# make gallery (deploy/run-gallery.sh): README's gallery block is what docs/images/gallery/gallery.json makes
# and names pictures of the recorded size; the check catches a block edited by hand, a missing picture and
# one of another size; and the script itself, on one demo at 160x90 into a private directory with a copy of
# the README. The full gallery (four demos at 1280x720) is `make gallery`, not a test.
find_program(POVSTREAM_GALLERY_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME gallery.readme_matches_json
         COMMAND ${POVSTREAM_GALLERY_PYTHON} ${PROJECT_SOURCE_DIR}/deploy/gallery.py check
                 ${PROJECT_SOURCE_DIR}/docs/images/gallery/gallery.json ${PROJECT_SOURCE_DIR}/README.md --size 1280x720)
add_test(NAME gallery.check_catches_edits
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_catches_edits.sh ${POVSTREAM_GALLERY_PYTHON} ${PROJECT_SOURCE_DIR})
add_test(NAME gallery.small_run
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/small_run.sh $<TARGET_FILE_DIR:povstream> ${PROJECT_SOURCE_DIR})
set_tests_properties(gallery.small_run PROPERTIES TIMEOUT 300 PROCESSORS 2 RUN_SERIAL TRUE)
