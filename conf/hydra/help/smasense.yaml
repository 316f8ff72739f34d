# `python pipelines/<stage>.py --help`: what the stage does, its config groups and its resolved config.
app_name: ${hydra.job.name}
header: "${hydra.help.app_name}"
footer: |-
  Override any key (key=value), choose a group option (group=option), add -m for a multirun sweep.
  Units are in the key names. Docs: README.md; pipeline: dvc.yaml; runs: mlflow ui.
template: |-
  ${hydra.help.header}

  Usage: python pipelines/${hydra.job.name}.py [group=option ...] [key=value ...]

  == Config groups (group=option) ==
  $APP_CONFIG_GROUPS

  == Resolved config (key=value to override) ==
  $CONFIG

  ${hydra.help.footer}
