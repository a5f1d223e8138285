# Heap gate: fails when a static library references heap allocation or exception throwing.
#   cmake -DNM=<toolchain nm> -DLIB=<lib.a> -DEXPECT=clean|dirty -P check_symbols.cmake
# EXPECT=dirty is the gate's own test: it must find every forbidden kind in a bad object.
foreach(v NM LIB EXPECT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "heap gate: ${v} not given")
  endif()
endforeach()
if(NOT EXISTS "${LIB}")
  message(FATAL_ERROR "heap gate: library '${LIB}' does not exist")
endif()
execute_process(COMMAND "${NM}" -C -u "${LIB}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "heap gate: '${NM} -C -u ${LIB}' failed (${rc}): ${err}")
endif()

# Patterns over demangled undefined-symbol lines ("                 U malloc").
# Each entry: kind name, "=>", regular expression.
set(kinds
  "operator new=>U operator new"
  "malloc=>U malloc$"
  "calloc=>U calloc$"
  "realloc=>U realloc$"
  "posix_memalign=>U (posix_memalign|aligned_alloc)$"
  "__cxa_throw=>U __cxa_(throw|allocate_exception)$"
  "std::__throw=>U std::__throw")
string(REPLACE "\n" ";" lines "${out}")
set(found_kinds "")
set(found_lines "")
foreach(k ${kinds})
  string(FIND "${k}" "=>" sep)
  string(SUBSTRING "${k}" 0 ${sep} kname)
  math(EXPR rs "${sep} + 2")
  string(SUBSTRING "${k}" ${rs} -1 kre)
  foreach(line ${lines})
    string(STRIP "${line}" s)
    if(s MATCHES "${kre}")
      list(APPEND found_kinds "${kname}")
      list(APPEND found_lines "${s}")
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES found_kinds)

if(EXPECT STREQUAL "clean")
  if(found_lines)
    list(REMOVE_DUPLICATES found_lines)
    string(REPLACE ";" "\n  " pretty "${found_lines}")
    message(FATAL_ERROR "heap gate: ${LIB} references forbidden symbols:\n  ${pretty}")
  endif()
  message(STATUS "heap gate: ${LIB} is clean")
elseif(EXPECT STREQUAL "dirty")
  set(required "operator new" "malloc" "calloc" "realloc" "__cxa_throw" "std::__throw")
  foreach(r ${required})
    list(FIND found_kinds "${r}" idx)
    if(idx EQUAL -1)
      message(FATAL_ERROR "heap gate self-test: '${r}' in ${LIB} was NOT detected (found: ${found_kinds})")
    endif()
  endforeach()
  message(STATUS "heap gate self-test: detected ${found_kinds}")
else()
  message(FATAL_ERROR "heap gate: EXPECT must be clean or dirty, got '${EXPECT}'")
endif()
