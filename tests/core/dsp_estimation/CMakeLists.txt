# Estimation toolkit of core/dsp (Kalman3, RTS smoothers, predictors, blend, distance constraints,
# rigid fit): against an independent dense least-squares solution, hand-computed sequences, and
# the allocation-counting harness.
gapless_add_test(test_dsp_estimation
  SOURCES test_kalman_rts.cpp test_kalman_dense.cpp test_predict_blend.cpp test_constraints_rigid.cpp test_no_alloc.cpp
  LIBS core ALLOC)
