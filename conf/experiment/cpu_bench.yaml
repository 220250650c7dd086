# @package _global_
# The former name of experiment=cpu_early, kept because the records of results/early/ (their
# commands and resolved configs) name it so: those published commands still run.
defaults:
  - cpu_early
name: cpu_bench
