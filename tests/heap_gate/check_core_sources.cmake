# Fails when core's sources include OS, I/O, clock or threading headers (core gets time as input,
# does no I/O and has no OS dependency). -DDIR=<core folder>
set(forbidden
  "unistd\\.h" "sys/" "pthread" "fcntl\\.h" "termios" "netinet" "arpa/" "gpiod"
  "systemd" "iostream" "fstream" "sstream" "cstdio" "stdio\\.h" "chrono" "thread" "mutex"
  "condition_variable" "future" "filesystem" "ctime" "time\\.h" "string>" "vector>" "map>"
  "memory>" "functional>" "regex" "stdexcept" "exception>")
file(GLOB_RECURSE files "${DIR}/*.hpp" "${DIR}/*.cpp")
set(bad "")
foreach(f ${files})
  file(STRINGS "${f}" incs REGEX "^[ \t]*#[ \t]*include")
  foreach(inc ${incs})
    foreach(p ${forbidden})
      if(inc MATCHES "<${p}")
        list(APPEND bad "${f}: ${inc}")
      endif()
    endforeach()
  endforeach()
endforeach()
if(bad)
  list(REMOVE_DUPLICATES bad)
  string(REPLACE ";" "\n  " pretty "${bad}")
  message(FATAL_ERROR "core includes headers it must not:\n  ${pretty}")
endif()
list(LENGTH files n)
message(STATUS "core sources clean (${n} files)")
