# @package _global_
# The former name of experiment=cpu_early_fewshot_steps, kept because the records of results/early/ (their
# commands and resolved configs) name it so: those published commands still run.
defaults:
  - cpu_early_fewshot_steps
name: cpu_bench_fewshot_steps
