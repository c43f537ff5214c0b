# The tape-fc Debian package (CPack DEB): `cpack` in a build tree (build/aarch64 gives the arm64
# package for the flight computer). Contents: /usr/bin/tape-fc, /etc/tape/fc.toml (a conffile),
# the systemd unit, the docs; maintainer scripts add the unprivileged user "tape".
set(deploy ${CMAKE_CURRENT_LIST_DIR})
install(TARGETS tape-fc RUNTIME DESTINATION bin)
install(FILES ${deploy}/fc.toml DESTINATION /etc/tape)
install(FILES ${deploy}/tape-fc.service DESTINATION /lib/systemd/system)
install(FILES ${deploy}/../README.md ${deploy}/../VEHICLE_LINK.md DESTINATION share/doc/tape-fc)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tape-fc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "TAPE tether-aware exploration planner: the flight daemon")
set(CPACK_PACKAGE_CONTACT "TAPE maintainers <maintainers@users.noreply.tape.example>")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The cross build knows its target; a host build asks dpkg.
if(TAPE_DEB_ARCH)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${TAPE_DEB_ARCH})
else()
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE arch OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${arch})
endif()
# tape-fc links OctoMap and its own libraries statically; the rest is Debian 12's toolchain runtime
# (set by hand: dpkg-shlibdeps cannot see a cross target's libraries); adduser for postinst, procps
# for the unit's ExecReload (/bin/kill; not essential in Debian, so a minimal image may lack it).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libc6 (>= 2.36), libstdc++6 (>= 12), libgcc-s1 (>= 12), adduser, procps")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${deploy}/conffiles ${deploy}/postinst ${deploy}/prerm ${deploy}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)  # the flight computer needs no symbols (keep the build tree's for debugging)
include(CPack)
