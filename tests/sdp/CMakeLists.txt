# Tests of sdp/ (one *_test.cc per sdp/*.cc, plus the SDPLIB parity test).
ceres_ik_test(sdp_problem_test SOURCES problem_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_sdpa_io_test SOURCES sdpa_io_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_eigensolver_test SOURCES eigensolver_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_solver_test SOURCES solver_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_sdplib_test SOURCES sdplib_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_preconditioner_test SOURCES preconditioner_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_augmented_lagrangian_test SOURCES augmented_lagrangian_test.cc LIBS CeresIk::sdp)
ceres_ik_test(sdp_constrained_manifold_test SOURCES constrained_manifold_test.cc LIBS CeresIk::sdp)
