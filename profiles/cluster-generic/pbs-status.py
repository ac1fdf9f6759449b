#!/usr/bin/env python3
"""Status of one PBS job for Snakemake: prints exactly one of running, success, failed.

Usage: pbs-status.py JOBID (the cluster-generic plugin's --cluster-generic-status-cmd).
Reads ``qstat -xf JOBID`` (PBS Pro / OpenPBS: finished jobs too, given job history on the
server: ``qmgr -c 'set server job_history_enable = True'``), else ``qstat -f JOBID``
(Torque keeps completed jobs in state C for its keep_completed time).
"""
import re
import subprocess
import sys
import time

FINISHED = {"F", "C"}  # PBS Pro finished, Torque completed
STATE = re.compile(r"job_state\s*(?:=\s*|>)\s*(\w)", re.I)
EXIT = re.compile(r"exit_status\s*(?:=\s*|>)\s*(-?\d+)", re.I)


def qstat(jobid):
    for args in (["qstat", "-xf", jobid], ["qstat", "-f", jobid]):
        try:
            out = subprocess.run(args, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if out.returncode == 0 and STATE.search(out.stdout):
            return out.stdout
    return None


def status(jobid, tries=3, pause=5.0):
    # A busy server may not answer at once; a job it no longer knows has left history.
    for k in range(tries):
        text = qstat(jobid)
        if text is not None:
            break
        if k + 1 < tries:
            time.sleep(pause)
    else:
        print(f"pbs-status: qstat does not know job {jobid}; counting it as failed "
              "(enable job history to keep finished jobs)", file=sys.stderr)
        return "failed"
    if STATE.search(text).group(1).upper() not in FINISHED:
        return "running"
    m = EXIT.search(text)
    return "success" if m and int(m.group(1)) == 0 else "failed"


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: pbs-status.py JOBID")
    print(status(sys.argv[1]))
