"""The pipeline parameters: params.yaml is conf/pipeline.yaml as `dvc exp run` composes it, every DVC stage
reads it and depends on exactly the sections it reads, and the values DVC composed reach the stage."""

from __future__ import annotations

import re

import pytest
import yaml
from omegaconf import OmegaConf

from smasense.config import apply_params_file, compose_config, compose_pipeline_params, params_drift, stage_params
from smasense.errors import ConfigError
from smasense.paths import repo_root

ROOT = repo_root()
DVC = yaml.safe_load((ROOT / "dvc.yaml").read_text())


def _stage_config_name(cmd: str) -> str:
    script = re.search(r"python (pipelines/\w+\.py)", cmd).group(1)
    return re.search(r'config_name="(\w+)"', (ROOT / script).read_text()).group(1)


def test_committed_params_yaml_is_the_composed_pipeline_config():
    assert params_drift(ROOT / "params.yaml") == {}, "recompose: dvc exp run (or see README, Parameters)"


def test_dvc_composes_params_yaml_from_conf_pipeline():
    dvc_config = (ROOT / ".dvc" / "config").read_text()
    assert re.search(r"\[hydra\][^\[]*enabled = true", dvc_config)
    assert re.search(r"\[hydra\][^\[]*config_name = pipeline", dvc_config)


@pytest.mark.parametrize("stage", sorted(DVC["stages"]))
def test_each_stage_reads_params_yaml_and_depends_on_exactly_the_sections_it_reads(stage):
    spec = DVC["stages"][stage]
    assert "paths.params_file=params.yaml" in spec["cmd"]
    cfg = compose_config(_stage_config_name(spec["cmd"]))
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    in_params_yaml = [s for s in cfg.pipeline_sections if OmegaConf.select(OmegaConf.create(params), s) is not None]
    chosen_from = list((cfg.get("pipeline_choices") or {}).values())  # e.g. the sweep's `model` is `models.<name>`
    assert sorted(spec["params"]) == sorted({*in_params_yaml, *chosen_from})
    stage_params(cfg)  # every declared section exists


def _params_file(tmp_path, overrides):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(compose_pipeline_params(overrides)))
    return path


def test_composed_values_reach_the_stage_and_the_command_line_still_wins(tmp_path):
    path = _params_file(tmp_path, ["train.lr=0.003", "profile=smoke", "controllers.pi_feedforward.kp=30"])
    cfg = compose_config("train", [f"paths.params_file={path}", "train.batch_size=64", "model=nn08"])
    assert cfg.train.lr == 0.003 and cfg.profile.name == "smoke"
    assert cfg.train.max_epochs == compose_config("train", ["profile=smoke"]).train.max_epochs  # resolved in the file
    assert cfg.train.batch_size == 64 and cfg.model.name == "nn08"  # the command line over the file
    assert compose_config("closedloop", [f"paths.params_file={path}"]).controllers.pi_feedforward.kp == 30
    assert compose_config("train").train.lr == 0.002  # no params file: conf/ alone
    assert stage_params(cfg)["train"]["lr"] == 0.003  # what MLflow logs and hashes


def test_an_architecture_in_the_params_file_is_what_the_sweep_trains(tmp_path):
    path = _params_file(tmp_path, ["models.nn10.h1.units=24"])
    assert compose_config("train", [f"paths.params_file={path}", "model=nn10"]).model.h1.units == 24
    assert compose_config("train", [f"paths.params_file={path}", "model=nn08"]).model.name == "nn08"
    by_hand = compose_config("train", [f"paths.params_file={path}", "model=nn10", "model.h1.units=12"])
    assert by_hand.model.h1.units == 12  # the command line's own model.* wins
    assert compose_config("train", ["model=nn10"]).model.h1.units == 16


def test_a_bad_params_file_is_named_with_the_key(tmp_path):
    params = compose_pipeline_params()
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({**params, "train": {**params["train"], "lrr": 0.1}}))
    with pytest.raises(ConfigError, match=r"params.yaml: train.lrr: not a parameter"):
        compose_config("train", [f"paths.params_file={path}"])
    del params["closedloop"]["monitor"]["holdoff_s"]
    path.write_text(yaml.safe_dump(params))
    with pytest.raises(ConfigError, match=r"lacks closedloop.monitor.holdoff_s"):
        compose_config("closedloop", [f"paths.params_file={path}"])
    with pytest.raises(ConfigError, match=r"nothere.yaml: not found"):
        compose_config("ingest", [f"paths.params_file={tmp_path / 'nothere.yaml'}"])
    path.write_text("train: [unclosed\n")
    with pytest.raises(ConfigError, match=r"not valid YAML"):
        compose_config("ingest", [f"paths.params_file={path}"])


def test_drift_names_what_differs(tmp_path):
    path = _params_file(tmp_path, ["closedloop.seed=12"])
    assert params_drift(path) == {"closedloop.seed": (12, 11)}


def test_without_a_params_file_the_config_is_unchanged():
    cfg = compose_config("export")
    assert apply_params_file(cfg) is cfg


@pytest.mark.parametrize("script", sorted(p.name for p in (ROOT / "pipelines").glob("*.py")))
def test_every_entry_point_has_help_that_points_at_its_parameters(script):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, str(ROOT / "pipelines" / script), "--help"], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    config_name = re.search(r'config_name="(\w+)"', (ROOT / "pipelines" / script).read_text()).group(1)
    assert f"conf/{config_name}.yaml" in out.stdout and "--cfg job --package" in out.stdout
    assert "profile: full, smoke" in out.stdout  # the config groups


def test_dvc_yaml_passes_dvcs_own_schema():
    """DVC reads dvc.yaml (a merge once left a metric without its `cache: false`, which DVC rejects)."""
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-m", "dvc", "stage", "list"], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def _entry(item) -> str:
    return str(next(iter(item))) if isinstance(item, dict) else str(item)


def stages_an_experiment_reruns(stages: dict, key: str) -> list[str]:
    """The stages ``dvc exp run -S key=...`` reruns: those with a ``params`` section the key is in, and every
    stage with a dependency on (or inside, or above) an output of one of them, transitively; in dvc.yaml order."""
    def reads(stage: str) -> bool:
        return any(key == p or key.startswith(f"{p}.") for p in map(_entry, stages[stage].get("params", [])))

    def outputs(stage: str) -> list[str]:
        return [_entry(o) for kind in ("outs", "metrics", "plots") for o in stages[stage].get(kind, [])]

    def touches(dep: str, out: str) -> bool:
        return dep == out or dep.startswith(f"{out}/") or out.startswith(f"{dep}/")

    reached = {s for s in stages if reads(s)}
    grew = True
    while grew:
        new = {s for s in stages if s not in reached and any(
            touches(_entry(d), o) for d in stages[s].get("deps", []) for r in reached for o in outputs(r))}
        reached |= new
        grew = bool(new)
    return [s for s in stages if s in reached]


def test_readme_says_which_stages_each_experiment_reruns():
    """README's `dvc exp run -S key=value   # reruns: ...` lines, against the graph dvc.yaml defines (the e2e
    test runs one of them, report.model, through DVC and sees the same)."""
    stages = DVC["stages"]
    lines = re.findall(r"dvc exp run -S ([\w.]+)=\S+\s+# reruns: ([^;\n]+)", (ROOT / "README.md").read_text())
    assert len(lines) >= 5, lines
    for key, claimed in lines:
        reruns = stages_an_experiment_reruns(stages, key) if key != "profile" else list(stages)
        expected = "every stage" if reruns == list(stages) else ", ".join(reruns)
        assert claimed.strip() == expected, (key, claimed, expected)
    assert stages_an_experiment_reruns(stages, "report.model") == ["report"]
