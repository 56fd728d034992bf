# The render farm's integration tests (docs/farm.md).
# farm.slurm_cluster: a throw-away single-node Slurm cluster on loopback starts, runs a job
# array and a dependent job, and stops leaving no process (its sbatch --wait clients included,
# also when the test process is killed outright) and no bound port; SKIPPED (77) where
# slurm-wlm and munge are not installed.
find_program(PYTHON3 python3 REQUIRED)
add_test(NAME farm.slurm_cluster COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster.py --self-check)
set_tests_properties(farm.slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS farm RUN_SERIAL TRUE)
# farm.slurm: sfftrace farm on that cluster and on this machine, against whole local renders;
# on this machine also the re-runs after a changed option, movie file or deleted output, and
# --dry-run. SKIPPED (77) when only the Slurm part cannot run and the rest passed.
add_test(NAME farm.slurm
  COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/farm_check.py --bin $<TARGET_FILE:sfftrace>
          --scene ${PROJECT_SOURCE_DIR}/scenes/logo.sff)
set_tests_properties(farm.slurm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS farm RUN_SERIAL TRUE)
