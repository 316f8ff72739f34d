# Every path a stage reads or writes, relative to the project root (absolute ones are kept).
root: ${oc.env:SMASENSE_ROOT,.}   # Hydra does not chdir (version_base 1.3): relative to the launch folder
raw: ${paths.root}/data/raw
interim: ${paths.root}/data/interim
processed: ${paths.root}/data/processed
models: ${paths.root}/models
reports: ${paths.root}/reports
reference: ${paths.root}/data/reference
# The pipeline parameters DVC composed (params.yaml): every dvc.yaml stage passes paths.params_file=params.yaml,
# and their values override conf/ (smasense.config.apply_params_file). null: conf/ alone (a stage run by hand).
params_file: null
