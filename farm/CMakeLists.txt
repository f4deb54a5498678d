# Rendering farms: a dataset's shards as Slurm array jobs (docs/farm.md), and an
# experiment's steps as Slurm jobs (farm_experiment: uses eval's step planner,
# so farm sits above eval; eval itself stays on core and OpenCV).
projmark_module(farm
  SOURCES farm_slurm.cpp farm_jobs.cpp farm_plan.cpp farm_dataset.cpp farm_experiment.cpp
          cli_farm.cpp
  DEPS projmark_generator projmark_eval projmark_core
  TESTS farm_slurm_test.cpp farm_jobs_test.cpp farm_plan_test.cpp farm_dataset_test.cpp
        farm_experiment_test.cpp)
projmark_command(farm farmMain "run a dataset's shards on Slurm: submit, status, merge, resume")
