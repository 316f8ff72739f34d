# A SLURM cluster through submitit (pip install -e '.[cluster]'): one job per sweep point.
#   python pipelines/train.py -m hydra/launcher=slurm hydra.launcher.partition=gpu 'model=glob(nn*)'
# Point MLFLOW_TRACKING_URI at a shared server (http://host:5000) so every node logs to one store.
defaults:
  - submitit_slurm
timeout_min: 30
cpus_per_task: 2
mem_gb: 8
nodes: 1
tasks_per_node: 1
