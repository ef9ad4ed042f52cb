# `cpack -G DEB` makes a Debian package; unpacked into a scratch root (dpkg-deb -x, no root
# needed) its firn runs a scene from the installed files: its own plugins, resources and scenes,
# found beside the program (README, "Installing").
find_program(FIRN_DPKG_DEB dpkg-deb)
if(FIRN_DPKG_DEB)
  set(FIRN_PACKAGE_WORK ${CMAKE_CURRENT_BINARY_DIR}/package_test)
  add_test(NAME package_deb_installs_and_runs
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/scripts/package_test.sh ${CMAKE_BINARY_DIR} ${FIRN_PACKAGE_WORK})
  set_tests_properties(package_deb_installs_and_runs PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
    ENVIRONMENT "OMP_WAIT_POLICY=passive"
    PASS_REGULAR_EXPRESSION "package: firn_[^\n]*\\.deb\n.*root/usr/lib/firn/plugins\n.*hertz_mindlin.*result floor_force_over_weight = [^\n]*\nrun from the package: ok")
endif()
