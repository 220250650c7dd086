root_dir: ${hydra:runtime.cwd}
data_dir: ${paths.root_dir}/data
log_dir: ${paths.root_dir}/runs
output_dir: ${hydra:runtime.output_dir}
records_dir: ${paths.root_dir}/results/records   # the published tables' per-job records (reuse_records=true reads them)
