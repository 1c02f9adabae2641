#!/bin/bash
# A design-space map on a SLURM cluster (see docs/maps.md). Submit from the repository root:
#   sbatch scripts/slurm_map.sbatch
#SBATCH --job-name=scmdao-map
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
export OPENMDAO_REPORTS=0 OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
# python -m mpi4py: an uncaught exception on one rank aborts them all instead of hanging
srun --mpi=pmi2 .venv/bin/python -m mpi4py -m scmdao.cli map cases/b_active.toml --grid 61x61 \
    --tmax 6,5.5,5,4.5 --out out/b_active_map_61
