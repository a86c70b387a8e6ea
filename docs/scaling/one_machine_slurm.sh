#!/usr/bin/env bash
# A Slurm "cluster" of this one machine, to try job arrays (Debian's slurm-wlm 22.05 and munge),
# run as root. Everything lives under DIR; stop it with: kill $(cat DIR/*.pid)
#   docs/scaling/one_machine_slurm.sh /tmp/slurm && export SLURM_CONF=/tmp/slurm/slurm.conf
set -euo pipefail
dir=${1:?usage: one_machine_slurm.sh DIR}
host=$(hostname -s)
mkdir -p "$dir"/{state,spool,log}
cat > "$dir/slurm.conf" <<CONF
ClusterName=egotrack
SlurmctldHost=$host
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
# munged refuses to run as root without --force; its own socket, so a system munge is untouched.
munged --force --socket="$dir/munge.sock" --log-file="$dir/log/munged.log" --pid-file="$dir/munged.pid" \
  --seed-file="$dir/munged.seed"
slurmctld -f "$dir/slurm.conf"
slurmd -f "$dir/slurm.conf"
sleep 2
SLURM_CONF="$dir/slurm.conf" sinfo
