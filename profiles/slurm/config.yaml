# Snakemake profile for SLURM clusters (snakemake-executor-plugin-slurm 2.x):
#
#   pip install -e '.[cluster]'          # the plugin, into the environment that has leakdem
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
#   snakemake --profile profiles/slurm sweep --configfile my-sweep.yaml   # a target goes before --configfile
#
# Run it from the repository root on a login node, inside a terminal multiplexer (tmux,
# screen): this Snakemake process submits every job with sbatch and waits for them. The
# compute nodes must see the repository and the virtual environment at the same paths.
#
# Edit before the first run: slurm_account and slurm_partition below (delete a line to
# use your cluster's default). Memory (mem_mb) and wall time (runtime, minutes) come from
# the rules themselves and grow with the profile's particle count (workflow/rules/
# common.smk: a case asks 19 min at particle_scale 3 and 19 h at the paper's scale on
# one core, from `snakemake -n`, 2026-12-15); a value under set-resources replaces a rule's own.

executor: slurm
jobs: 100                  # jobs queued or running at once
latency-wait: 60           # seconds to wait for outputs to appear on a shared filesystem
retries: 1                 # a retry gets twice the runtime (the rules scale it by attempt)
# A retried case job resumes from its own last checkpoint (results/<profile>/work/<key>/).
keep-going: true           # one failed sweep point does not stop the others
rerun-incomplete: true
printshellcmds: true

default-resources:
  slurm_account: CHANGE_ME_account
  slurm_partition: CHANGE_ME_partition
  # Only for rules that declare none: 2 GB, 1 h.
  mem_mb: 2000
  runtime: 60
  # Grace period: SIGTERM 120 s before a job's time limit (SLURM signals every step of the
  # job, the rule's command among them; SIGKILL follows at the limit, after KillWait).
  # `leakdem case` then stops at its next safe step, writes a checkpoint of it and exits
  # 143; the retry (retries: 1, twice the runtime) resumes there (--auto-resume). What the
  # stop costs (2026-12-22, this repository's 2-core machine, one engine thread):
  #   particle_scale 3 (15,200 disks): a checkpoint of 18.8 MB (41 % through the run; about
  #     33 MB at its end) writes in 0.7-0.8 s; SIGTERM to exit measured 1.0 s;
  #   particle_scale 1 (146,000 disks, estimated x9.6): a checkpoint of 180-320 MB in
  #     7-13 s, plus up to one seepage interval (100 steps, about 3 s) and a solve: ~20 s.
  # A case without water polls at its rebuilds and output samples: 1-7 s at scale 3; at
  # scale 1 a jammed one (no rebuild) may need up to one output interval (~14,000 steps,
  # minutes) and then falls back to its last periodic checkpoint. Bed, shear and
  # calibrate keep no checkpoint: they exit 143 at once and start again from zero.
  # A rule's own slurm_extra under set-resources replaces this one: repeat the flag there.
  slurm_extra: "'--signal=TERM@120'"

# Threads per job (numba threads, and the --cpus-per-task the plugin asks for). A case
# runs ~1.9x faster on two threads than on one, and its runtime request follows; one
# thread gives the most cases per core-hour, two the shortest wall time.
set-threads:
  bed: 2
  case: 1
  shear_test: 1
  calibrate: 1

set-resources:
  # Examples (uncomment and edit): a partition for the long cases, extra sbatch flags.
  # case:
  #   slurm_partition: CHANGE_ME_long_partition
  #   slurm_extra: "'--qos=long --signal=TERM@120'"

# SLURM's own output of each job (beside the rule's log under results/<profile>/logs/).
slurm-logdir: results/slurm-logs
