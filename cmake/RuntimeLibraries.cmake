# Libraries the binaries open on first use (dlopen) instead of at process
# start: they and their dependencies cost ~40 ms of dynamic loading per
# process (matio pulls in HDF5, curl, GnuTLS, Kerberos, LDAP; Ipopt MUMPS,
# LAPACK, gfortran), which every command paid, whether it read a .mat file or
# ran Ipopt or not. Only their headers are used at build time; the shared
# object names (SONAME) are recorded here so the ABI matches the headers.
function(diffeocert_soname out_var library_name hint_dirs)
  find_library(_lib_${library_name} NAMES ${library_name} HINTS ${hint_dirs})
  if(NOT _lib_${library_name})
    message(FATAL_ERROR "lib${library_name} not found (needed for its SONAME)")
  endif()
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${_lib_${library_name}} OUTPUT_VARIABLE _dump RESULT_VARIABLE _rc)
  string(REGEX MATCH "SONAME +([^ \n]+)" _match "${_dump}")
  if(NOT _rc EQUAL 0 OR NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "cannot read the SONAME of ${_lib_${library_name}}")
  endif()
  set(${out_var} ${CMAKE_MATCH_1} PARENT_SCOPE)
endfunction()

diffeocert_soname(DIFFEOCERT_MATIO_SONAME matio "${MATIO_LIBRARY_DIRS}")
diffeocert_soname(DIFFEOCERT_IPOPT_SONAME ipopt "${IPOPT_LIBRARY_DIRS}")
message(STATUS "Opened on first use: ${DIFFEOCERT_MATIO_SONAME}, ${DIFFEOCERT_IPOPT_SONAME}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/runtime_libraries.h.in
               ${CMAKE_BINARY_DIR}/generated/diffeocert/runtime_libraries.h @ONLY)
