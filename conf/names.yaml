# The names the stages choose and where their valid choices are, for the whole pipeline in one place: a key of
# a mapping in the config (`wires`: its keys) or the list of the names themselves. Every stage config includes
# this file; smasense.config.check_names checks the keys under the sections the stage reads (pipeline_sections)
# before any work, so an unknown name stops it with the valid choices. A null value ("all of them") is not checked.
# tests/test_names.py fails when a stage's key that holds such a name is missing here.
name_choices:
  simulate.wires: wires
  crosswire.wires: wires
  crosswire.model: models
  crosswire.reuse_trained: wires
  crosswire.few_shot_source: wires
  export.wires: wires
  export.models: models
  export.register: models
  export.mcu.models: models
  table1.wire: wires
  # aggregate and tune before the closed loop they read: closedloop.aggregate_wire is ${aggregate.wire}
  aggregate.wire: wires
  aggregate.model: models
  aggregate.controllers: controllers
  tune.wire: wires
  tune.scenario: scenarios
  tune.controllers: controllers
  tune.feedback: [laser, self_sensing]
  closedloop.main_wire: wires
  closedloop.wires: wires
  closedloop.aggregate_wire: wires
  closedloop.estimator: models
  closedloop.estimator_source: [sweep, aggregate]
  closedloop.controllers: controllers
  closedloop.all_wire_controllers: controllers
  closedloop.scenarios: scenarios
  closedloop.all_wire_scenarios: scenarios
  closedloop.plot_scenarios: scenarios
  closedloop.seed_gain_scenarios: scenarios
  closedloop.feedback: [laser, self_sensing]
  closedloop.gain_sets: [seed, tuned]
  closedloop.tracking_gap.controller: controllers
  closedloop.tracking_gap.scenario: scenarios
  report.wire: wires
  report.model: models
  calibrate.shared_wires: wires
  calibrate.extra_training_wires: wires
  calibrate.validation_wires: wires
  calibrate.blind_wires: wires
  calibrate.model: models
