"""The project's configs: composing them outside a Hydra app, the pipeline parameters DVC composed, and the
sections of them each stage reads.

Every stage config (``conf/<stage>.yaml``) includes ``conf/pipeline.yaml``, the parameters of the whole
pipeline. ``dvc exp run`` composes that file, with any ``-S key=value`` overrides, into ``params.yaml``; a DVC
stage passes ``paths.params_file=params.yaml`` and :func:`apply_params_file` lays those values over the
stage's config, so what DVC tracks is what the stage ran with.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, OmegaConf

from smasense.errors import ConfigError
from smasense.paths import conf_dir

log = logging.getLogger("smasense")
_ABSENT = object()


def compose_config(config_name: str, overrides: list[str] | None = None) -> DictConfig:
    """The config ``conf/<config_name>.yaml`` with ``overrides``, exactly as the entry point sees it.

    Inside a running Hydra app (a stage composing another stage's config) Hydra is already initialized
    on ``conf/``, so compose directly.
    """
    if GlobalHydra.instance().is_initialized():
        cfg = compose(config_name=config_name, overrides=list(overrides or []))
    else:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose(config_name=config_name, overrides=list(overrides or []))
    return apply_params_file(cfg, overrides)


def _leaves(tree: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a.b": value}`` for every leaf of a nested mapping (lists are leaves)."""
    if not isinstance(tree, dict):
        return {prefix: tree}
    out: dict[str, Any] = {}
    for key, value in tree.items():
        out.update(_leaves(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def _override_targets(overrides: list[str] | None) -> list[str]:
    """The config keys that command-line overrides set (``wire@wires.type1=type2`` sets ``wires.type1``)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(overrides=[o for o in overrides or [] if not o.startswith("hydra")])
    return [o.package or o.key_or_group for o in parsed]


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def apply_params_file(cfg: DictConfig, overrides: list[str] | None = None) -> DictConfig:
    """``cfg`` with the pipeline parameters of ``cfg.paths.params_file`` (DVC's ``params.yaml``) laid over it.

    Without a params file (``paths.params_file`` null: a stage run by hand) ``cfg`` is returned as is. The
    file must hold exactly the parameters conf/ defines: a key conf/ lacks is a typo or a removed parameter,
    and a key the file lacks means it was composed before conf/ gained it. Values that differ from conf/ (the
    experiment's ``-S`` overrides, or conf/ edited since the file was composed) are logged, and the file wins,
    since it is what DVC tracks; only the command line's own ``overrides`` (e.g. a sweep's ``model=...``, or
    ``train.progress_bar=false``) win over the file. ``cfg.pipeline_choices`` maps a group the command line
    chooses to its tree in the file (``{model: models}``: the chosen ``model`` is the file's ``models.<name>``).
    """
    params_file = OmegaConf.select(cfg, "paths.params_file")
    if not params_file:
        return cfg
    path = Path(params_file)
    if not path.is_absolute():
        path = Path(str(cfg.paths.root)) / path
    if not path.is_file():
        raise ConfigError(f"{path}: not found (`dvc exp run` composes it from conf/pipeline.yaml)")
    try:
        params = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping of pipeline parameters")
    ours = _leaves({key: OmegaConf.to_container(cfg[key], resolve=True) for key in params if key in cfg})
    theirs = _leaves(params)
    unknown = sorted(set(theirs) - set(ours))
    if unknown:
        raise ConfigError(f"{path}: {', '.join(unknown[:5])}: not a parameter of conf/pipeline.yaml "
                          f"({len(unknown)} unknown key(s))")
    missing = sorted(set(ours) - set(theirs))
    if missing:
        raise ConfigError(f"{path}: lacks {', '.join(missing[:5])} ({len(missing)} key(s)) that conf/ defines: it "
                          "was composed from an older conf/; `dvc exp run` composes it again")
    read = [str(s) for s in cfg.get("pipeline_sections") or params]  # report what this stage reads ...
    targets = _override_targets(overrides)  # ... and not what its command line sets anyway

    def under(key: str, prefixes: list[str]) -> bool:
        return any(key == p or key.startswith(f"{p}.") for p in prefixes)

    changed = {k: (theirs[k], ours[k]) for k in sorted(theirs)
               if theirs[k] != ours[k] and under(k, read) and not under(k, targets)}
    if changed:
        log.info("%s sets %d parameter(s) this stage reads other than conf/ does (the experiment's -S overrides, "
                 "or conf/ edited since it was composed): %s", path.name, len(changed),
                 "; ".join(f"{k}={_short(v)} (conf/: {_short(c)})" for k, (v, c) in list(changed.items())[:12]))
    merged = OmegaConf.merge(cfg, params)
    for key in targets:  # the command line's own values win over the file
        value = OmegaConf.select(cfg, key, default=_ABSENT)
        if value is not _ABSENT:
            OmegaConf.update(merged, key, value, merge=False, force_add=True)
    for key, tree in (cfg.get("pipeline_choices") or {}).items():  # e.g. model = the file's models.<model.name>
        name = str(cfg[key].name)
        if name in params.get(tree, {}) and not any(t.startswith(f"{key}.") for t in targets):
            OmegaConf.update(merged, key, merged[tree][name], merge=False)
    OmegaConf.set_struct(merged, OmegaConf.is_struct(cfg))  # a typo in a stage's own keys still fails
    return merged


def stage_params(cfg: DictConfig) -> dict[str, Any]:
    """The resolved sections the stage reads (``cfg.pipeline_sections``, e.g. ``[train, profile.name]``).

    They are its MLflow params and its ``config_hash``; dvc.yaml lists the same sections as the stage's
    params (a test keeps the two equal), so DVC reruns a stage exactly when one of them changes.
    """
    out: dict[str, Any] = {}
    for section in cfg.pipeline_sections:
        node = out
        *parents, last = str(section).split(".")
        for p in parents:
            node = node.setdefault(p, {})
        value = OmegaConf.select(cfg, str(section), default=_ABSENT)
        if value is _ABSENT:
            raise ConfigError(f"pipeline_sections: '{section}' is not in the config")
        node[last] = OmegaConf.to_container(value, resolve=True) if isinstance(value, DictConfig) else value
    return out


def _reads(cfg: DictConfig, key: str) -> bool:
    """Whether ``key`` lies in (or holds) a section the stage reads (``cfg.pipeline_sections``)."""
    return any(key == s or key.startswith(f"{s}.") or s.startswith(f"{key}.")
               for s in map(str, cfg.get("pipeline_sections") or []))


def _choices(cfg: DictConfig, key: str, source) -> list[str]:
    """The valid names of ``key``: the keys of the section ``source`` names, or ``source`` itself (a list)."""
    if not isinstance(source, str):
        return [str(v) for v in source]
    valid_node = OmegaConf.select(cfg, source, default=None)
    if not isinstance(valid_node, DictConfig):
        raise ConfigError(f"name_choices: '{source}' (the choices of {key}) is not a section of the config")
    return [str(k) for k in valid_node]


def check_names(cfg: DictConfig) -> None:
    """Stop before any work when a name the stage's config chooses is not one it can run.

    ``cfg.name_choices`` (conf/names.yaml) maps a key holding a name or a list of names (``closedloop.scenarios``)
    to where the valid names are: the key of a mapping in the config (``scenarios``: its keys) or a list of the
    names themselves. The keys under the sections the stage reads are checked; a null value (``export.wires:
    null``, "all of them") or a null section above the key (``closedloop.tracking_gap: null``) is not.
    """
    for key, source in (cfg.get("name_choices") or {}).items():
        key = str(key)
        chosen = OmegaConf.select(cfg, key, default=_ABSENT)
        if chosen is _ABSENT and not _under_null(cfg, key):  # a typo here would silently check nothing
            raise ConfigError(f"name_choices: '{key}' is not a key of the config")
        if chosen is _ABSENT or chosen is None or not _reads(cfg, key):
            continue
        names = [chosen] if isinstance(chosen, str) else [str(n) for n in chosen]
        valid = _choices(cfg, key, source)
        unknown = [n for n in names if n not in valid]
        if unknown:
            where = f" (conf/pipeline.yaml: {source})" if isinstance(source, str) else ""
            raise ConfigError(f"{key}: unknown name(s) {', '.join(map(repr, unknown))}; valid choices: "
                              f"{', '.join(valid)}{where}")
    check_required_names(cfg)


FEW_SHOT_KINDS = ("fine_tuned", "scratch")   # crosswire's few-shot models (nets/crosswire.py)
CALIBRATED_EXPORT = "calibrated_export"      # calibrate's per-wire exports (nets/calibrate.py)


def required_choices(cfg: DictConfig) -> list[str]:
    """The names ``baselines.required`` may hold: what the stages call the models whose failed fit can stop them
    (Table 1 and crosswire: ``nn10``; crosswire's ``nn10_few_shot_<kind>``; calibrate's ``nn10_reference`` and
    ``calibrated_export``; the closed loop's ``<controller>_inverse``). A misspelt name would silently turn its
    gate off."""
    models = [str(m) for m in (cfg.get("models") or {})]
    return [*models, *(f"{m}_few_shot_{k}" for m in models for k in FEW_SHOT_KINDS),
            *(f"{m}_reference" for m in models), *(f"{c}_inverse" for c in (cfg.get("controllers") or {})),
            CALIBRATED_EXPORT]


def check_required_names(cfg: DictConfig) -> None:
    if not _reads(cfg, "baselines.required") or OmegaConf.select(cfg, "baselines.required", default=None) is None:
        return
    valid = required_choices(cfg)
    unknown = [str(n) for n in cfg.baselines.required if str(n) not in valid]
    if unknown:
        raise ConfigError(f"baselines.required: unknown name(s) {', '.join(map(repr, unknown))}; valid choices: "
                          f"{', '.join(valid)}")


def _under_null(cfg: DictConfig, key: str) -> bool:
    """Whether a section above ``key`` is null (then ``key`` is absent by choice, not by a typo)."""
    parts = key.split(".")
    return any(OmegaConf.select(cfg, ".".join(parts[:k]), default=_ABSENT) is None for k in range(1, len(parts)))


def compose_pipeline_params(overrides: list[str] | None = None) -> dict[str, Any]:
    """``conf/pipeline.yaml`` with ``overrides``, composed and resolved exactly as ``dvc exp run`` writes it to
    params.yaml (DVC's own ``compose_and_dump``)."""
    import tempfile

    from dvc.utils.hydra import compose_and_dump

    GlobalHydra.instance().clear()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "params.yaml"
        compose_and_dump(out, str(conf_dir()), None, "pipeline", tmp, list(overrides or []))
        GlobalHydra.instance().clear()
        return yaml.safe_load(out.read_text())


def params_drift(params_file: Path) -> dict[str, tuple[Any, Any]]:
    """``{key: (params_file's value, conf/'s value)}`` where ``params_file`` differs from conf/pipeline.yaml."""
    theirs = _leaves(yaml.safe_load(Path(params_file).read_text()) or {})
    ours = _leaves(compose_pipeline_params())
    return {k: (theirs.get(k, "<absent>"), ours.get(k, "<absent>")) for k in sorted(set(theirs) | set(ours))
            if theirs.get(k, "<absent>") != ours.get(k, "<absent>")}


def main() -> int:
    """``python -m smasense.config``: warn when params.yaml is not conf/pipeline.yaml (``make run`` calls it)."""
    from smasense.paths import repo_root

    drift = params_drift(repo_root() / "params.yaml")
    if drift:
        print(f"note: params.yaml differs from conf/pipeline.yaml at {len(drift)} key(s): "
              + "; ".join(f"{k}: {a!r} (conf/: {b!r})" for k, (a, b) in list(drift.items())[:8])
              + "\n  dvc repro runs with params.yaml as it is (an applied experiment?); `dvc exp run` composes it "
                "from conf/ first.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
