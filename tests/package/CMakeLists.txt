# The CMake package and the Debian package, as users meet them (installed, outside this tree).
add_test(NAME package.cmake
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/package_check.py
          --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR})
add_test(NAME package.deb
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/deb_check.py --build ${PROJECT_BINARY_DIR}
          --scene ${PROJECT_SOURCE_DIR}/scenes/logo.sff
          --patch-scene ${PROJECT_SOURCE_DIR}/scenes/patch_dome.sff)
set_tests_properties(package.cmake package.deb PROPERTIES LABELS package TIMEOUT 600)
