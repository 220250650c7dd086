# @package _global_
# The former name of experiment=cpu_early_symsol1, kept because the records of results/early/ (their
# commands and resolved configs) name it so: those published commands still run.
defaults:
  - cpu_early_symsol1
name: cpu_bench_symsol1
