# Rendering farms: a dataset's shards as Slurm array jobs (docs/farm.md).
projmark_module(farm
  SOURCES farm_slurm.cpp farm_jobs.cpp farm_plan.cpp farm_dataset.cpp cli_farm.cpp
  DEPS projmark_generator projmark_core
  TESTS farm_slurm_test.cpp farm_jobs_test.cpp farm_plan_test.cpp farm_dataset_test.cpp)
projmark_command(farm farmMain "run a dataset's shards on Slurm: submit, status, merge, resume")
