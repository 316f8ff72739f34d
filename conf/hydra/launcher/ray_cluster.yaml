# A Ray cluster (pip install -e '.[cluster]'; `ray start --head` or an existing cluster's address).
#   python pipelines/train.py -m hydra/launcher=ray_cluster 'model=glob(nn*)'
defaults:
  - ray
ray:
  init:
    address: null             # null: start or join a local cluster; "auto" or "ray://host:10001" for a remote one
  remote:
    num_cpus: 1
