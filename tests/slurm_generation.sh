#!/usr/bin/env bash
# Primitive generation on Slurm (issue 14): a one-node cluster on this machine (munged,
# slurmctld, slurmd, all in a temporary folder, on free ports), deploy/slurm/submit.sh runs a
# 4-task generate array and the merge after it; the merged file must hold exactly the primitives
# of an unsharded run of the same seeds, state for state.
# Exits 77 (skipped) where Slurm or munge is not installed.
#   usage: slurm_generation.sh MPPI_DB
set -euo pipefail
tool=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
root=$(cd "$(dirname "$0")/.." && pwd)
for b in munged slurmctld slurmd sbatch sinfo; do
  command -v "$b" >/dev/null || { echo "SKIP: $b not installed (apt-get install slurmctld slurmd slurm-client munge)"; exit 77; }
done
[[ $(id -u) -eq 0 ]] || { echo "SKIP: the test cluster runs its daemons as root (SlurmUser=root)"; exit 77; }
dir=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -n 20 "$dir"/*.log "$dir"/out/*.out 2>/dev/null; exit 1; }
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# munge with its own key and socket: nothing of the machine's own is touched.
mkdir -p "$dir"/{state,spool,out} && chmod 700 "$dir"
dd if=/dev/urandom of="$dir/munge.key" bs=1024 count=1 status=none && chmod 400 "$dir/munge.key"
munged --foreground --force --key-file="$dir/munge.key" --socket="$dir/munge.sock" --pid-file="$dir/munged.pid" \
  --log-file="$dir/munged.log" --seed-file="$dir/munge.seed" >"$dir/munged.stdout.log" 2>&1 &
pids+=($!)
host=$(hostname -s)
cat > "$dir/slurm.conf" <<CONF
ClusterName=mppitest
SlurmctldHost=$host
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
for _ in $(seq 50); do [[ -S $dir/munge.sock ]] && break; sleep 0.1; done
slurmctld -D -i >"$dir/slurmctld.stdout.log" 2>&1 &
pids+=($!)
slurmd -D >"$dir/slurmd.stdout.log" 2>&1 &
pids+=($!)
for _ in $(seq 300); do sinfo -h -o %T 2>/dev/null | grep -qE "^idle" && break; sleep 0.2; done
sinfo -h -o "%N %T %c" | grep -q idle || fail "the one-node cluster did not come up"
echo "cluster up: $(sinfo -h -o '%N %T, %c CPUs')"

count=8
generate_flags=(--nodes 10)
"$root/deploy/slurm/submit.sh" --out "$dir/out" --tasks 4 --count $count --mppi-db "$tool" --wait -- "${generate_flags[@]}" \
  || fail "the array or its merge failed"
merged=$dir/out/primitives.db
[[ -f $merged ]] || fail "no merged database"
for i in 0 1 2 3; do [[ -f $dir/out/shard-$i.db ]] || fail "task $i wrote no shard"; done

# The same seeds, unsharded, on this machine.
"$tool" --db "$dir/whole.db" init --model thesis-sim >/dev/null
"$tool" --db "$dir/whole.db" generate --count $count "${generate_flags[@]}" >"$dir/whole.log" 2>&1
q() { sqlite3 "$merged" "ATTACH '$dir/whole.db' AS w; $1"; }
merged_n=$(sqlite3 "$merged" "SELECT count(*) FROM primitive")
whole_n=$(sqlite3 "$dir/whole.db" "SELECT count(*) FROM primitive")
same=$(q "SELECT count(*) FROM main.primitive p JOIN w.primitive u USING (seed) WHERE p.states = u.states AND
          p.rotor_thrusts = u.rotor_thrusts AND p.controls = u.controls AND p.duration_s = u.duration_s AND
          p.w1_x = u.w1_x AND p.w2_y = u.w2_y AND p.w3_z = u.w3_z AND p.solver = u.solver")
bins_merged=$(sqlite3 "$merged" "SELECT count(*) FROM primitive_bin")
bins_whole=$(sqlite3 "$dir/whole.db" "SELECT count(*) FROM primitive_bin")
seeds=$(sqlite3 "$merged" "SELECT count(DISTINCT seed) FROM generation_log")
echo "merged $merged_n primitives, unsharded $whole_n, identical $same; bins $bins_merged / $bins_whole; seeds logged $seeds"
((whole_n > 0)) || fail "the unsharded run stored nothing"
[[ $merged_n -eq $whole_n && $same -eq $whole_n ]] || fail "the merged file differs from the unsharded run"
[[ $bins_merged -eq $bins_whole ]] || fail "bin rows differ"
[[ $seeds -eq $count ]] || fail "$seeds of $count seeds logged"
"$tool" --db "$merged" check | tail -1
echo "PASS"
