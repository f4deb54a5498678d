# PROJMARK_ISA: the instruction set every target of the project is compiled for.
#
#   auto (default)  x86-64-v3 when the configuring machine's CPU has AVX, AVX2,
#                   FMA, BMI1 and BMI2 (checked by running a probe; every such
#                   CPU has v3's F16C, LZCNT and MOVBE too, and clang 14's
#                   __builtin_cpu_supports knows no "f16c") and the compiler
#                   accepts -march=x86-64-v3; baseline otherwise.
#   x86-64-v3       -march=x86-64-v3 (AVX2 + FMA + BMI2; Haswell / Zen 1 and newer).
#   baseline        the compiler's default target (x86-64), runs on any x86-64 CPU.
#
# Why project-wide: Eigen's alignment (EIGEN_MAX_ALIGN_BYTES 32 with AVX, 16
# without) and every inline function in a shared header would otherwise differ
# between translation units, an ABI / one-definition-rule mismatch (the former
# renderer-only -mavx2 option crashed bench_render). One flag in
# add_compile_options() before any add_subdirectory() reaches every library,
# test, bench and fuzz target alike.
#
# A v3 binary needs a v3 CPU at run time. Its bytes are the same on any thread
# count and shard split, but a v3 build and a baseline build may differ in the
# last bits (the compiler contracts a*b+c into FMA), so a farm runs one build:
# with older nodes, configure -DPROJMARK_ISA=baseline. Code whose output is
# committed bit for bit (assets/: the parts' meshes) opts out of contraction
# with -ffp-contract=off (a codegen choice, no ABI change).
include_guard(GLOBAL)
include(CheckCXXCompilerFlag)

set(PROJMARK_ISA auto CACHE STRING "Instruction set of every target: auto | x86-64-v3 | baseline")
set_property(CACHE PROJMARK_ISA PROPERTY STRINGS auto x86-64-v3 baseline)
if(NOT PROJMARK_ISA MATCHES "^(auto|x86-64-v3|baseline)$")
  message(FATAL_ERROR "PROJMARK_ISA must be auto, x86-64-v3 or baseline, not '${PROJMARK_ISA}'")
endif()

set(_projmark_isa_chosen baseline)
set(_projmark_isa_why "requested")
if(PROJMARK_ISA STREQUAL "x86-64-v3")
  set(_projmark_isa_chosen x86-64-v3)
elseif(PROJMARK_ISA STREQUAL "auto")
  check_cxx_compiler_flag(-march=x86-64-v3 PROJMARK_COMPILER_HAS_X86_64_V3)
  if(NOT PROJMARK_COMPILER_HAS_X86_64_V3)
    set(_projmark_isa_why "auto: the compiler does not accept -march=x86-64-v3")
  elseif(CMAKE_CROSSCOMPILING)
    set(_projmark_isa_why "auto: cross-compiling, the target CPU is unknown")
  else()
    # Cached per build directory (the result of the machine that configured it).
    if(NOT DEFINED PROJMARK_HOST_HAS_X86_64_V3)
      set(_probe ${CMAKE_BINARY_DIR}/CMakeFiles/projmark_isa_probe.cpp)
      file(WRITE ${_probe}
           "int main() {\n"
           "  __builtin_cpu_init();\n"
           "  const bool v3 = __builtin_cpu_supports(\"avx\") && __builtin_cpu_supports(\"avx2\") &&\n"
           "                  __builtin_cpu_supports(\"fma\") && __builtin_cpu_supports(\"bmi\") &&\n"
           "                  __builtin_cpu_supports(\"bmi2\");\n"
           "  return v3 ? 0 : 1;\n"
           "}\n")
      try_run(_run_result _compile_result ${CMAKE_BINARY_DIR}/CMakeFiles/projmark_isa_probe ${_probe})
      if(NOT _compile_result)
        message(STATUS "projmark ISA: the CPU probe did not compile with this compiler")
        set(PROJMARK_HOST_HAS_X86_64_V3 OFF CACHE INTERNAL "configuring CPU supports x86-64-v3")
      elseif(_run_result EQUAL 0)
        set(PROJMARK_HOST_HAS_X86_64_V3 ON CACHE INTERNAL "configuring CPU supports x86-64-v3")
      else()
        set(PROJMARK_HOST_HAS_X86_64_V3 OFF CACHE INTERNAL "configuring CPU supports x86-64-v3")
      endif()
    endif()
    if(PROJMARK_HOST_HAS_X86_64_V3)
      set(_projmark_isa_chosen x86-64-v3)
      set(_projmark_isa_why "auto: this CPU has AVX2, FMA and BMI2")
    else()
      set(_projmark_isa_why "auto: this CPU (or the probe) lacks one of AVX2, FMA, BMI2")
    endif()
  endif()
endif()

if(_projmark_isa_chosen STREQUAL "x86-64-v3")
  add_compile_options(-march=x86-64-v3)
endif()
# The ISA actually used, for the manifest-minded and for tests that want to know.
set(PROJMARK_ISA_CHOSEN ${_projmark_isa_chosen} CACHE INTERNAL "instruction set in use")
message(STATUS "projmark ISA: ${_projmark_isa_chosen} (PROJMARK_ISA=${PROJMARK_ISA}; ${_projmark_isa_why})")
