"""Unknown names stop a stage before any work, with the name and the valid choices (not omegaconf's
ConfigKeyError after the C build)."""

from __future__ import annotations

import copy
import functools
import logging

import pytest
from omegaconf import DictConfig, ListConfig, OmegaConf

from smasense.cli import run_entry
from smasense.config import check_names, compose_config
from smasense.errors import ConfigError

from smasense.paths import conf_dir

# every stage: each conf/<stage>.yaml but the pipeline's parameters and the names file they all include
STAGES = sorted(p.stem for p in conf_dir().glob("*.yaml") if p.stem not in ("pipeline", "names"))
NAMED = ("wires", "models", "controllers", "scenarios")  # the sections whose keys are names


@functools.cache
def _composed(stage: str):
    return compose_config(stage)


def _reads(cfg, key: str) -> bool:
    return any(key == s or key.startswith(f"{s}.") for s in map(str, cfg.pipeline_sections))


def _name_keys():
    """(stage, key, choices) for every name key under the sections the stage reads."""
    for stage in STAGES:
        cfg = _composed(stage)
        for key, source in cfg.name_choices.items():
            if _reads(cfg, str(key)) and OmegaConf.select(cfg, str(key), default=None) is not None:
                yield stage, str(key), source


def _leaves(node, prefix: str):
    if isinstance(node, DictConfig):
        for k in node:
            yield from _leaves(node._get_node(k)._dereference_node(), f"{prefix}.{k}")
    else:
        yield prefix, node._value() if hasattr(node, "_value") else node


def test_every_stage_key_that_holds_a_name_is_checked():
    """A key of a section a stage reads whose value is a wire, model, controller or scenario name (or a list of
    them) is in conf/names.yaml: a new key of that kind cannot go unchecked. Hydra's own config groups (the
    sweep's `model=`, calibrate's `wire=`) are Hydra's to refuse, with its list of options."""
    unchecked = []
    for stage in STAGES:
        cfg = _composed(stage)
        names = {group: {str(k) for k in cfg[group]} for group in NAMED}
        for section in map(str, cfg.pipeline_sections):
            node = OmegaConf.select(cfg, section)
            if section.split(".")[0] in (*NAMED, *(cfg.get("pipeline_choices") or {})) or not isinstance(node, DictConfig):
                continue
            for key, value in _leaves(OmegaConf.create(OmegaConf.to_container(node, resolve=True)), section):
                chosen = [value] if isinstance(value, str) else list(value) if isinstance(value, ListConfig) else []
                if chosen and all(isinstance(c, str) for c in chosen) and key not in cfg.name_choices and \
                        any(set(chosen) <= group for group in names.values()):
                    unchecked.append(f"{stage}: {key}")
    assert not unchecked, "keys holding names that conf/names.yaml does not check: " + "; ".join(unchecked)


def test_every_stage_checks_names():
    assert {"aggregate", "calibrate", "tune", "closedloop", "crosswire", "export", "report", "simulate",
            "table1"} <= {stage for stage, _, _ in _name_keys()}


@pytest.mark.parametrize("stage,key,source", list(_name_keys()), ids=lambda x: str(x))
def test_an_unknown_name_is_refused_with_the_valid_choices(stage, key, source):
    cfg = copy.deepcopy(_composed(stage))
    check_names(cfg)  # the shipped config is valid
    valid = list(cfg[source]) if isinstance(source, str) else list(source)
    chosen = OmegaConf.select(cfg, key)
    OmegaConf.update(cfg, key, "no_such_name" if isinstance(chosen, str) or chosen is None else
                     [*chosen, "no_such_name"], merge=False)
    with pytest.raises(ConfigError, match=rf"{key}: unknown name\(s\) 'no_such_name'; valid choices: .*{valid[-1]}"):
        check_names(cfg)


@pytest.mark.parametrize("stage,override,message", [
    ("closedloop", "closedloop.scenarios=[paper_multisine,paper_multisne]",
     "closedloop.scenarios: unknown name(s) 'paper_multisne'; valid choices: paper_multisine"),
    ("closedloop", "closedloop.gain_sets=[seed,bogus]", "closedloop.gain_sets: unknown name(s) 'bogus'; valid "
                                                          "choices: seed, tuned"),
    ("aggregate", "aggregate.model=bogus", "aggregate.model: unknown name(s) 'bogus'; valid choices: nn01, "),
    ("aggregate", "aggregate.wire=bogus", "aggregate.wire: unknown name(s) 'bogus'; valid choices: type1, "),
    ("calibrate", "calibrate.model=bogus", "calibrate.model: unknown name(s) 'bogus'; valid choices: nn01, "),
    ("tune", "tune.wire=bogus", "tune.wire: unknown name(s) 'bogus'; valid choices: type1, "),
])
def test_the_entry_point_stops_before_the_stage_runs(caplog, stage, override, message):
    """An unknown name: exit status 2 and one line naming the key and the choices, and the stage (aggregate's
    cleaning of its outputs, the C build, the simulations, a training in a worker) never starts."""
    cfg = compose_config(stage, [override])
    started = []
    with caplog.at_level(logging.ERROR, logger="smasense"), pytest.raises(SystemExit) as exit_:
        run_entry(started.append, cfg)
    assert exit_.value.code == 2 and not started
    assert message in caplog.text


def test_a_misspelt_name_choices_key_is_itself_an_error():
    cfg = compose_config("report")
    OmegaConf.update(cfg, "name_choices", {"report.modle": "models"}, merge=False, force_add=True)
    with pytest.raises(ConfigError, match="name_choices: 'report.modle' is not a key"):
        check_names(cfg)


def test_a_sweep_that_matches_no_model_stops_with_the_pattern_and_the_models(tmp_path):
    """`python pipelines/train.py -m 'model=glob(zz*)'` launched no job and exited 0."""
    import subprocess
    import sys

    from smasense.paths import repo_root

    done = subprocess.run([sys.executable, str(repo_root() / "pipelines" / "train.py"), "-m", "model=glob(zz*)",
                           "wire=type1", "tracking.enabled=false", f"hydra.sweep.dir={tmp_path}"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "model=glob(zz*) matches no model; the options (conf/model/): nn01, nn02" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_sweep_that_matches_models_goes_on():
    from smasense.cli import check_group_sweeps

    check_group_sweeps(["-m", "model=glob(nn0*)", "wire=type1"])
    check_group_sweeps(["model=nn10", "wire=type1"])  # no multirun: nothing to check


def test_a_sweep_naming_an_unknown_model_anywhere_in_its_list_stops_before_any_job(monkeypatch):
    """The sweeper composes only its first job up front: `-m model=nn01,nn02,nn99` must stop before nn01 and
    nn02 train, naming nn99 and the models there are (review rev11c M1)."""
    import pytest

    from smasense import cli

    errors = []
    monkeypatch.setattr(cli.log, "error", lambda fmt, *args: errors.append(fmt % args))
    for argv in (["-m", "model=nn01,nn02,nn99", "wire=type1"], ["-m", "model=nn99", "wire=type1"]):
        with pytest.raises(SystemExit) as stop:
            cli.check_group_sweeps(argv)
        assert stop.value.code == 2
    assert all(e.startswith("configuration error: nn99 is no model; the options (conf/model/): nn01, nn02")
               for e in errors) and len(errors) == 2
    cli.check_group_sweeps(["-m", "model=nn01,nn10", "wire=type1,type2"])   # every name there: goes on


def test_a_misspelt_required_baseline_name_stops_the_stage_with_the_valid_names():
    """baselines.required gates the failed-fit errors: a typo there would silently turn a gate off (rev11c L5)."""
    import pytest

    from smasense.config import check_names, compose_config
    from smasense.errors import ConfigError

    for stage in ("calibrate", "table1", "crosswire", "closedloop"):
        check_names(compose_config(stage, ["profile=full"]))   # the pipeline's own names pass
    with pytest.raises(ConfigError, match=r"baselines.required: unknown name\(s\) 'calibrated_exprot'.*"
                                          r"valid choices: .*nn10_few_shot_scratch.*pi_feedforward_inverse.*"
                                          r"calibrated_export"):
        check_names(compose_config("calibrate", ["baselines.required=[nn10,calibrated_exprot]"]))
    with pytest.raises(ConfigError, match="'nn1O'"):
        check_names(compose_config("table1", ["baselines.required=[nn1O]"]))


@pytest.mark.parametrize("fault, said", [
    (lambda cfg: cfg.train.no_such_setting, "Key 'no_such_setting' is not in struct (at 'train.no_such_setting')"),
    (lambda cfg: OmegaConf.create({"gain": "${no.such.key}"}).gain, "Interpolation key 'no.such.key' not found"),
    (lambda cfg: OmegaConf.create({"gain": "???"}).gain, "missing value for 'gain'"),
])
def test_an_omegaconf_error_in_a_stage_is_one_line_saying_what_it_is(caplog, fault, said):
    """A stage that reads a key the config lacks, or an interpolation that points nowhere: exit status 2 and
    omegaconf's own reason with its key (every such error was once reported as a 'missing key')."""
    cfg = compose_config("report")
    with caplog.at_level(logging.ERROR, logger="smasense"), pytest.raises(SystemExit) as exit_:
        run_entry(fault, cfg)
    assert exit_.value.code == 2
    assert f"configuration error: {said}" in caplog.text and "Traceback" not in caplog.text
    assert "missing key" not in caplog.text


def test_an_omegaconf_message_that_names_its_key_does_not_repeat_it():
    from smasense.cli import omegaconf_message

    class Named(Exception):
        full_key = "train.lr"

    assert omegaconf_message(Named("Value 'x' of 'train.lr' is not a float")) == \
        "Value 'x' of 'train.lr' is not a float"
    assert omegaconf_message(Named("Value 'x' is not a float")) == "Value 'x' is not a float (at 'train.lr')"
