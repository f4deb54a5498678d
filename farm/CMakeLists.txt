# Rendering farms: a dataset's shards as Slurm array jobs (docs/farm.md).
projmark_module(farm
  SOURCES farm_slurm.cpp farm_jobs.cpp farm_plan.cpp
  DEPS projmark_core
  TESTS farm_slurm_test.cpp farm_jobs_test.cpp farm_plan_test.cpp)
