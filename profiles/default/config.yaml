# Local execution: snakemake reads profiles/default (beside the Snakefile) by default.
# Threads, resources and the executor live here, not in the science config.
cores: 2
rerun-incomplete: true   # a killed shear run resumes from its checkpoint
keep-going: true         # a failed run does not stop unrelated ones
printshellcmds: false
show-failed-logs: true
latency-wait: 5
