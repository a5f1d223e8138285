# gapless_scratch_check: identification from scratch on single frames of real recordings
# (docs/ENGINE.md, "Identification from scratch"). Host only.
add_executable(gapless_scratch_check scratch_check.cpp)
target_link_libraries(gapless_scratch_check PRIVATE host_sim_lib gapless_warnings)
