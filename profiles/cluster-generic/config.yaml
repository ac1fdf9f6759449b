# Snakemake profile for any batch system with a submit command and a shared filesystem
# (snakemake-executor-plugin-cluster-generic), written for PBS Pro / OpenPBS:
#
#   pip install -e '.[test]'             # or: pip install snakemake-executor-plugin-cluster-generic
#   snakemake --profile profiles/cluster-generic --configfile config/paper.yaml
#
# On SLURM use profiles/slurm instead. Run it from the repository root on a login node,
# inside tmux or screen; the compute nodes must see the repository and the virtual
# environment at the same paths. The test suite runs this profile against a stand-in
# PBS (tests/workflow/fake_cluster/), so the submit template below is checked on every
# run of the tests.
#
# Edit before the first run: the queue (-q) and account (-A) in the submit command, if
# your site wants them. Other batch systems: replace the three commands, e.g.
#   Torque: qsub -N smk.{rule} -l nodes=1:ppn={threads},mem={resources.mem_mb}mb,walltime={resources.runtime}:00 -j oe -o {log}.cluster -V
#   SGE:    qsub -terse -cwd -V -N smk.{rule} -pe smp {threads} -l h_vmem={resources.mem_mb}M,h_rt={resources.runtime}:00 -j y -o {log}.cluster
#   LSF:    bsub -J smk.{rule} -n {threads} -M {resources.mem_mb}M -W {resources.runtime} -wa TERM -wt 2 -o {log}.cluster
# with a status command that prints exactly one of running, success, failed for a job id
# (pbs-status.py shows how) and the system's cancel command.

executor: cluster-generic
# {threads}, {resources.mem_mb} and {resources.runtime} (minutes; PBS reads M:SS) are
# the rule's own, sized from the profile's particle count (workflow/rules/common.smk).
# The batch system's output of a job goes beside the rule's log, as <log>.cluster.
cluster-generic-submit-cmd: >-
  qsub -N smk.{rule}
  -l select=1:ncpus={threads}:mem={resources.mem_mb}mb
  -l walltime={resources.runtime}:00
  -j oe -o {log}.cluster -V
cluster-generic-status-cmd: pbs-status.py
# Grace period. PBS Pro / OpenPBS sends SIGTERM to a job at its walltime and SIGKILL the
# queue's kill_delay later (PBS's default 10 s; an administrator sets it per queue, e.g.
# `qmgr -c "set queue workq kill_delay = 120"`); qsub has no option to signal earlier.
# `leakdem case` stops at its next safe step on SIGTERM, writes a checkpoint of it and
# exits 143, and the retry resumes there (--auto-resume). That takes about 1 s at
# particle_scale 3 (measured: a checkpoint of 18.8 MB in 0.7-0.8 s, SIGTERM to exit
# 1.0 s) and ~20 s at the paper's scale (estimated: 180-320 MB), so a queue running
# paper-scale cases needs kill_delay >= 60 s; with 10 s such a case is killed before its
# checkpoint is written and its retry resumes from the last periodic checkpoint instead
# (leakage.checkpoint_interval). LSF signals earlier itself: `-wa TERM -wt 2` (above)
# sends SIGTERM 2 minutes before the run limit.
cluster-generic-cancel-cmd: qdel
jobs: 50                          # jobs queued or running at once
seconds-between-status-checks: 30
latency-wait: 60                  # seconds to wait for outputs on a shared filesystem
retries: 1                        # a retry gets twice the runtime (the rules scale it by attempt)
# A retried case job resumes from its own last checkpoint (results/<profile>/work/<key>/).
keep-going: true
rerun-incomplete: true
printshellcmds: true

default-resources:
  # Only for rules that declare none: 2 GB, 1 h.
  mem_mb: 2000
  runtime: 60

set-threads:
  bed: 2
  case: 1                         # 2 threads: ~1.9x faster; the runtime request follows

# A value here replaces a rule's own request, e.g.:
# set-resources:
#   case:
#     runtime: 600
