# The thin `projmark` main: a dispatch table generated from the subcommands the
# modules registered with projmark_command(), plus the command lines that
# combine modules: `experiment` runs eval's experiment runner locally or
# submits its steps through farm/ (Slurm).
projmark_command(experiment runExperimentCommand "run an experiment grid end to end (generate, train, eval, Tables 3/5, report), resumable, or as Slurm jobs (--farm slurm)")
get_property(commands GLOBAL PROPERTY PROJMARK_COMMANDS)
set(PROJMARK_COMMAND_DECLS "")
set(PROJMARK_COMMAND_ROWS "")
foreach(entry IN LISTS commands)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 cmd_name)
  list(GET parts 1 cmd_function)
  list(GET parts 2 cmd_summary)
  string(APPEND PROJMARK_COMMAND_DECLS "int ${cmd_function}(int argc, char** argv);\n")
  string(APPEND PROJMARK_COMMAND_ROWS "    {\"${cmd_name}\", \"${cmd_summary}\", &projmark::${cmd_function}},\n")
endforeach()
configure_file(commands.inc.in ${CMAKE_CURRENT_BINARY_DIR}/commands.inc @ONLY)

add_executable(projmark projmark.cpp cli_experiment.cpp)
target_include_directories(projmark PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(projmark PRIVATE PROJMARK_VERSION="${PROJECT_VERSION}")
set(module_libs projmark_core)
foreach(lib projmark_scenes projmark_renderer projmark_assets projmark_trainer projmark_generator projmark_farm projmark_eval)
  if(TARGET ${lib})
    list(APPEND module_libs ${lib})
  endif()
endforeach()
target_link_libraries(projmark PRIVATE ${module_libs})
