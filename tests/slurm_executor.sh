#!/usr/bin/env bash
# `--executor slurm` through a real single-node Slurm started here (munged, slurmctld and
# slurmd of Debian's munge and slurm-wlm, everything under a temporary folder).
# `semesh ablate` on a 2 x 2 grid of short simulated recordings: its results.md equals the
# local executor's (but for the timing columns), --status reads back each run, a second
# call submits nothing, and a failing run is reported with its job id and log, not
# resubmitted unless --resubmit-failed. `semesh batch` on a list of the same recordings:
# the meshes and batch.md equal the local executor's (but for the timing columns), a
# missing recording's run is reported failed with its job id and resubmitted only on
# request. Exits 77 (skipped) only where Slurm cannot start, saying why.
set -euo pipefail
build_dir=$(cd "$1" && pwd)
semesh="$build_dir/bin/semesh"
skip() { echo "SKIPPED: $*"; exit 77; }

[ "$(id -u)" -eq 0 ] || skip "a private slurmd runs jobs as root here; this test is not root"
for t in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$t" > /dev/null || skip "$t is not installed (apt-get install slurm-wlm munge; scripts/deps.sh does)"
done
[ -r /etc/munge/munge.key ] || skip "/etc/munge/munge.key is missing (Debian's munge package creates it)"

work=$(mktemp -d)
export SLURM_CONF="$work/slurm.conf"
cleanup() {
  scancel --quiet -u root > /dev/null 2>&1 || true
  for pid_file in "$work/slurmd.pid" "$work/slurmctld.pid" "$work/munge/munged.pid"; do
    [ -f "$pid_file" ] && kill "$(cat "$pid_file")" 2> /dev/null || true
  done
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT

mkdir -p "$work/munge" "$work/state" "$work/spool"
munged --force --socket="$work/munge/socket" --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed" --key-file=/etc/munge/munge.key || skip "munged did not start: $(tail -3 "$work/munge/munged.log" 2>/dev/null)"
port=$((20000 + RANDOM % 20000))
cat > "$SLURM_CONF" <<CONF
ClusterName=semesh_test
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ReturnToService=2
MinJobAge=600
NodeName=localhost CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -f "$SLURM_CONF" || skip "slurmctld did not start: $(tail -3 "$work/slurmctld.log" 2>/dev/null)"
slurmd -f "$SLURM_CONF" || skip "slurmd did not start: $(tail -3 "$work/slurmd.log" 2>/dev/null)"
for _ in $(seq 60); do
  [ "$(sinfo -h -o %t 2>/dev/null)" = "idle" ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %t 2>/dev/null)" = "idle" ] || skip "the node never became idle: $(tail -3 "$work/slurmd.log" 2>/dev/null)"
echo "single-node Slurm up (port $port)"

# Two short recordings and a 2 x 2 grid over them.
cd "$work"
for seed in 3 4; do
  "$semesh" sim --duration 2 --beams 16 --columns 256 --cameras 0 --seed $seed --out "rec$seed" > /dev/null
done
cat > base.yaml <<'YAML'
source: {plugin: rosbag, path: rec3/recording.bag, topics: {lidar: /os_cloud_node/points}, lidar_only: true}
calibration: {lidar_imu: rec3/lidar_imu.yaml}
odometry: {plugin: trajectory_file, path: rec3/gt_trajectory.tum}
map: {voxel_size: 0.2}
integrator: {plugin: semantic_tsdf}
mesher: {plugin: marching_cubes}
exporters: [{plugin: ply}]
YAML
recording() { echo "  - {name: seed$1, gt: rec$1/gt_points.ply, set: [source.path=rec$1/recording.bag, odometry.path=rec$1/gt_trajectory.tum, calibration.lidar_imu=rec$1/lidar_imu.yaml]}"; }
{
  echo "base: base.yaml"
  echo "recordings:"; recording 3; recording 4
  echo "variants:"
  echo "  - {name: coarse, set: []}"
  echo "  - {name: fine, set: [map.voxel_size=0.15]}"
  echo "eval: {samples: 20000, tau: 0.3, thresholds: [0.1, 0.3]}"
} > grid.yaml

"$semesh" ablate grid.yaml --out local --jobs 2 > local.log

"$semesh" ablate grid.yaml --out cluster --executor slurm --dry-run > dry.log
grep -q "#SBATCH --job-name=semesh-ablate" dry.log || { echo "--dry-run did not print the array script"; cat dry.log; exit 1; }
grep -q "dry run: nothing submitted" dry.log || { echo "--dry-run did not say it submitted nothing"; exit 1; }
[ -z "$(squeue -h)" ] || { echo "--dry-run submitted a job"; squeue; exit 1; }
[ -f cluster/slurm/tasks.sbatch ] && [ -f cluster/slurm/collect.sbatch ] || { echo "no job scripts in cluster/slurm"; exit 1; }

"$semesh" ablate grid.yaml --out cluster --executor slurm --cpus-per-task 1 | tee submit.log
grep -q "submitted 4 of 4 runs as job array" submit.log

# Wait for the collect job, reading the status as a user would.
wait_for_collect() {
  for _ in $(seq 300); do
    "$semesh" ablate --status "$1" > status.log
    grep -q "collect job: done" status.log && return 0
    grep -q "collect job: ended without" status.log && return 0
    sleep 1
  done
  echo "the collect job did not finish in 300 s"; cat status.log; tail -20 "$work/slurmctld.log"; return 1
}
wait_for_collect cluster
cat status.log
grep -q "runs: 4 done; collect job: done" status.log || { echo "--status does not report 4 done runs"; exit 1; }

# results.md: the same as the local executor's, but for the three timing columns.
without_timings() { python3 - "$1" <<'PY'
import sys
for line in open(sys.argv[1]):
    cells = line.rstrip("\n").split("|")
    # table rows: | Method | Acc | Comp | F1 | F1@... | integrator ms | mesher s | wall s |
    print("|".join(cells[:-4]) if line.startswith("|") and len(cells) > 5 else line.rstrip("\n"))
PY
}
diff <(without_timings local/results.md) <(without_timings cluster/results.md) || { echo "results.md differs from the local executor's"; exit 1; }
[ -f cluster/results.csv ] || { echo "no results.csv"; exit 1; }

# Nothing left to do: a second call submits nothing.
"$semesh" ablate grid.yaml --out cluster --executor slurm > again.log
grep -q "nothing to submit: 4 of 4 runs are done" again.log || { echo "a finished grid was submitted again"; cat again.log; exit 1; }

# A run that fails: reported with its job id and log; resubmitted only when asked.
sed 's/fine, set: \[map.voxel_size=0.15\]/fine, set: [odometry.path=missing.tum]/' grid.yaml > failing.yaml
"$semesh" ablate failing.yaml --out failing --executor slurm --cpus-per-task 1 > /dev/null
wait_for_collect failing
grep -q "failed" status.log || { echo "--status does not report the failed runs"; cat status.log; exit 1; }
grep -q "missing.tum" status.log || { echo "--status does not show the failed run's log"; cat status.log; exit 1; }
"$semesh" ablate failing.yaml --out failing --executor slurm > failing_again.log || true
grep -q "failed in job [0-9]*_1" failing_again.log || { echo "a failed run is not named with its job id"; cat failing_again.log; exit 1; }
grep -q "2 failed runs are not submitted again" failing_again.log || { echo "failed runs were resubmitted without --resubmit-failed"; cat failing_again.log; exit 1; }
"$semesh" ablate failing.yaml --out failing --executor slurm --resubmit-failed --cpus-per-task 1 > resubmit.log
grep -q "submitted 2 of 4 runs" resubmit.log || { echo "--resubmit-failed did not submit just the failed runs"; cat resubmit.log; exit 1; }
wait_for_collect failing
echo "ablate on slurm: results.md as the local executor's; status, reuse and resubmission as documented"

# semesh batch: one pipeline over a text list of the recordings; the threads fixed, so that
# the meshes of both executors are comparable byte for byte.
cat > batch_pipeline.yaml <<'YAML'
vars: {recording: nowhere}
calibration: {lidar_imu: ${recording}/lidar_imu.yaml}
source: {plugin: rosbag, path: ${recording}/recording.bag, topics: {lidar: /os_cloud_node/points}, lidar_only: true}
odometry: {plugin: trajectory_file, path: ${recording}/gt_trajectory.tum}
map: {voxel_size: 0.2}
integrator: {plugin: semantic_tsdf, threads: 2}
mesher: {plugin: marching_cubes, threads: 2}
exporters: [{plugin: ply}]
YAML
printf 'rec3\nrec4\n' > season.txt
"$semesh" batch season.txt --pipeline batch_pipeline.yaml --out batch_local > batch_local.log
"$semesh" batch season.txt --pipeline batch_pipeline.yaml --out batch_dry --executor slurm --dry-run > batch_dry.log
grep -q "#SBATCH --job-name=semesh-batch" batch_dry.log && grep -q "dry run: nothing submitted" batch_dry.log \
  || { echo "batch --dry-run did not print the scripts"; cat batch_dry.log; exit 1; }
grep -q -- "--pipeline '$work/batch_pipeline.yaml'" batch_dry/slurm/tasks.sbatch || { echo "the task script does not pass --pipeline on"; cat batch_dry/slurm/tasks.sbatch; exit 1; }
[ -z "$(squeue -h)" ] || { echo "batch --dry-run submitted a job"; squeue; exit 1; }
"$semesh" batch season.txt --pipeline batch_pipeline.yaml --out batch_cluster --executor slurm --cpus-per-task 1 | tee batch_submit.log
grep -q "submitted 2 of 2 runs as job array" batch_submit.log
wait_for_batch() {
  for _ in $(seq 300); do
    "$semesh" batch --status "$1" > status.log
    grep -q "collect job: done\|collect job: ended without" status.log && return 0
    sleep 1
  done
  echo "the batch's collect job did not finish in 300 s"; cat status.log; return 1
}
wait_for_batch batch_cluster
cat status.log
grep -q "runs: 2 done; collect job: done (batch.md written)" status.log || { echo "batch --status does not report 2 done runs"; exit 1; }
for r in rec3 rec4; do
  cmp batch_local/$r/mesh.ply batch_cluster/$r/mesh.ply || { echo "the Slurm run of $r made another mesh than the local one"; exit 1; }
done
# batch.md without the columns that time the runs (Wall s, Real time, Peak RSS MiB) and the totals line.
batch_table() { python3 - "$1" <<'PY'
import sys
for line in open(sys.argv[1]):
    cells = line.rstrip("\n").split("|")
    if line.startswith("|") and len(cells) > 8:
        print("|".join(cells[:5] + cells[7:8] + cells[9:]))
    elif "runs done" in line:
        print(line.split(";")[0])
    else:
        print(line.rstrip("\n"))
PY
}
diff <(batch_table batch_local/batch.md) <(batch_table batch_cluster/batch.md) || { echo "batch.md differs from the local executor's"; exit 1; }
"$semesh" batch season.txt --pipeline batch_pipeline.yaml --out batch_cluster --executor slurm > batch_again.log
grep -q "nothing to submit: 2 of 2 runs are done" batch_again.log || { echo "a finished batch was submitted again"; cat batch_again.log; exit 1; }

# A recording that cannot be read: its run fails on Slurm, is named with its job id, and is
# resubmitted only with --resubmit-failed.
mkdir -p hollow
printf 'rec3\nhollow\n' > with_hollow.txt
"$semesh" batch with_hollow.txt --pipeline batch_pipeline.yaml --out batch_failing --executor slurm --cpus-per-task 1 > /dev/null
wait_for_batch batch_failing
grep -q "hollow  failed: semesh run failed" status.log || { echo "batch --status does not report the failed run"; cat status.log; exit 1; }
grep -q "lidar_imu.yaml" status.log || { echo "batch --status does not show the failed run's log"; cat status.log; exit 1; }
"$semesh" batch with_hollow.txt --pipeline batch_pipeline.yaml --out batch_failing --executor slurm > batch_failing_again.log || true
grep -q "hollow: failed in job [0-9]*_1" batch_failing_again.log || { echo "the failed run is not named with its job id"; cat batch_failing_again.log; exit 1; }
"$semesh" batch with_hollow.txt --pipeline batch_pipeline.yaml --out batch_failing --executor slurm --resubmit-failed --cpus-per-task 1 > batch_resubmit.log
grep -q "submitted 1 of 2 runs" batch_resubmit.log || { echo "--resubmit-failed did not submit just the failed run"; cat batch_resubmit.log; exit 1; }
wait_for_batch batch_failing
grep -q "| hollow | failed" batch_failing/batch.md || { echo "batch.md does not list the failed run"; cat batch_failing/batch.md; exit 1; }
echo "batch on slurm: meshes and batch.md as the local executor's; status, reuse and resubmission as documented"
