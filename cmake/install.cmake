# `cmake --install build [--prefix P]`: the executables in P/bin, the data they find
# beside themselves (model/data_dirs.h) in P/share/flexlab/{config,web}, the clients and
# the docs in P/share/flexlab and P/share/doc/flexlab; `scripts/package` makes a .deb of
# the same with CPack. web/node_modules (three, uplot) must be there: scripts/setup runs npm ci.
include(GNUInstallDirs)
set(FLEXLAB_DATA ${CMAKE_INSTALL_DATADIR}/flexlab)
set(FLEXLAB_DOC ${CMAKE_INSTALL_DATADIR}/doc/flexlab)

install(TARGETS flexlab flexlab-rig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${FLEXLAB_SOURCE_DIR}/config/ DESTINATION ${FLEXLAB_DATA}/config)
# The dashboard: its own files, and of its npm packages the files the page loads and their licences.
install(FILES ${FLEXLAB_SOURCE_DIR}/web/index.html ${FLEXLAB_SOURCE_DIR}/web/instructor.html
  ${FLEXLAB_SOURCE_DIR}/web/runs.html ${FLEXLAB_SOURCE_DIR}/web/sweeps.html ${FLEXLAB_SOURCE_DIR}/web/style.css
  DESTINATION ${FLEXLAB_DATA}/web)
install(DIRECTORY ${FLEXLAB_SOURCE_DIR}/web/js DESTINATION ${FLEXLAB_DATA}/web)
foreach(package three uplot)
  if(NOT EXISTS ${FLEXLAB_SOURCE_DIR}/web/node_modules/${package})
    message(WARNING "web/node_modules/${package} is missing: run scripts/setup before installing")
  endif()
endforeach()
install(FILES ${FLEXLAB_SOURCE_DIR}/web/node_modules/three/build/three.module.js
  ${FLEXLAB_SOURCE_DIR}/web/node_modules/three/build/three.core.js
  DESTINATION ${FLEXLAB_DATA}/web/node_modules/three/build)
install(FILES ${FLEXLAB_SOURCE_DIR}/web/node_modules/three/LICENSE DESTINATION ${FLEXLAB_DATA}/web/node_modules/three)
install(DIRECTORY ${FLEXLAB_SOURCE_DIR}/web/node_modules/uplot/dist DESTINATION ${FLEXLAB_DATA}/web/node_modules/uplot)
install(FILES ${FLEXLAB_SOURCE_DIR}/web/node_modules/uplot/LICENSE DESTINATION ${FLEXLAB_DATA}/web/node_modules/uplot)
install(DIRECTORY ${FLEXLAB_SOURCE_DIR}/clients/ DESTINATION ${FLEXLAB_DATA}/clients PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${FLEXLAB_SOURCE_DIR}/docs/ DESTINATION ${FLEXLAB_DOC})
install(FILES ${FLEXLAB_SOURCE_DIR}/README.md DESTINATION ${FLEXLAB_DOC})
install(FILES ${FLEXLAB_SOURCE_DIR}/deploy/flexlab.service DESTINATION ${FLEXLAB_DATA}/deploy)

# The .deb (scripts/package): the runtime libraries it links, from Debian.
# cpack installs what it packages without building the rest (the tests) first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY TRUE)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME flexlab)
set(CPACK_PACKAGE_VENDOR FlexLab)
set(CPACK_PACKAGE_CONTACT "FlexLab <flexlab@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Simulation, control and a browser dashboard for flexible mechatronic systems")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)   # dpkg-shlibdeps: SUNDIALS, SLICOT, LAPACK, libsodium, libstdc++
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
