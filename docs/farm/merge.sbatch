#!/bin/bash
# Merges docs/farm/frame.sbatch's parts once its tasks have ended (submit with
# --dependency=afterany:JOBID). Fails, listing the missing pixel windows and sample ranges,
# if a task failed or was cut short; then resubmit those tasks and this job.
#SBATCH --job-name=strata-merge
#SBATCH --output=logs/merge-%j.log
set -euo pipefail
strata merge --check parts/part-*.exr
strata merge parts/part-*.exr -o "${FRAME:-frame.exr}"
