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

  == Parameters (key=value to override) ==
  Every parameter of the pipeline is in conf/pipeline.yaml; `pipeline_sections` in conf/${hydra.job.config_name}.yaml
  lists the sections this stage reads. Print one, resolved, with
    python pipelines/${hydra.job.name}.py --cfg job --package <section>     (e.g. --package profile)

  ${hydra.help.footer}
