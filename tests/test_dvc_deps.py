"""A DVC graph that cannot go stale: every stage depends on every project module its entry point imports.

The imports are derived, not listed: a static walk of the import statements (module level and inside functions,
absolute and relative) from the stage's script in ``pipelines/`` and from the ``_target_`` callables its composed
config names (Hydra callbacks, excitation generators; resolved, so interpolated ones count), followed transitively
through ``src/smasense``; and the configs (``conf/<name>.yaml``) the stage composes at run time (another stage's
config, e.g. the aggregate stage's train and export), with their own targets, to a fixed point. A stage that runs
a module or config it does not depend on would let ``dvc repro`` call stale outputs up to date after it changes.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from smasense.paths import repo_root

ROOT = repo_root()
SRC = ROOT / "src"
PACKAGE = "smasense"
DVC = yaml.safe_load((ROOT / "dvc.yaml").read_text())


def module_file(name: str, src: Path = SRC) -> Path | None:
    """The file of project module ``name`` (``smasense.nets`` -> ``src/smasense/nets/__init__.py``), or None."""
    base = src.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _package_of(path: Path, src: Path) -> str:
    """The dotted package that holds ``path`` (the module itself for an ``__init__.py``)."""
    parts = path.relative_to(src).with_suffix("").parts
    return ".".join(parts[:-1])


def imported_modules(path: Path, src: Path = SRC) -> set[str]:
    """The ``smasense`` modules the file at ``path`` imports, anywhere in it (also inside functions)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from .x import y / from .. import y
                if not path.is_relative_to(src):
                    continue
                base = _package_of(path, src).split(".")
                base = base[:len(base) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            found.add(origin)
            found.update(f"{origin}.{alias.name}" for alias in node.names)  # `from pkg import module`
    return {name for name in found if name.split(".")[0] == PACKAGE and module_file(name, src)}


def with_parents(name: str) -> set[str]:
    """Importing ``a.b.c`` runs ``a``, ``a.b`` and ``a.b.c``."""
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts) + 1)}


def transitive_module_files(roots: set[str], entry: Path | None = None, src: Path = SRC) -> set[Path]:
    """The files of every project module reached from ``roots`` (and from the script ``entry``)."""
    todo = set(roots) | (imported_modules(entry, src) if entry else set())
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        for mod in with_parents(name) - seen:
            seen.add(mod)
            todo |= imported_modules(module_file(mod, src), src)
    return {module_file(m, src) for m in seen}


def _stage_script(spec: dict) -> Path:
    return ROOT / re.search(r"python (pipelines/\w+\.py)", spec["cmd"]).group(1)


def _entry_config_name(script: Path) -> str:
    return re.search(r'config_name="(\w+)"', script.read_text()).group(1)


COMPOSERS = {"compose_config": 0, "inner_config": 1}  # the call and the position of the config name it composes


def composed_config_names(path: Path) -> set[str]:
    """The names of the configs the file composes at run time: string literals passed to
    ``compose_config(name, ...)``, ``inner_config(cfg, name, ...)`` or ``compose(config_name=...)``. A name held in
    a variable (``inner_config``'s own ``compose_config(name, ...)``) is found at its callers."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if not isinstance(node, ast.Call):
            continue
        func = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
        args = [*([node.args[COMPOSERS[func]]] if func in COMPOSERS and len(node.args) > COMPOSERS[func] else []),
                *(k.value for k in node.keywords if k.arg == "config_name")]
        names |= {a.value for a in args if isinstance(a, ast.Constant) and isinstance(a.value, str)}
    return names


def _compose(name: str, conf: Path = ROOT / "conf"):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        return compose(config_name=name, return_hydra_config=True)


def targets_in(tree) -> set[str]:
    """Every ``_target_`` string anywhere in a resolved config tree."""
    if isinstance(tree, dict):
        own = {tree["_target_"]} if isinstance(tree.get("_target_"), str) else set()
        return own.union(*(targets_in(v) for v in tree.values()))
    if isinstance(tree, list):
        return set().union(*(targets_in(v) for v in tree))
    return set()


def target_module(target: str, src: Path = SRC) -> str | None:
    """The project module that defines a ``_target_`` (``pkg.mod.func``, ``pkg.mod.Class.method``)."""
    parts = target.split(".")
    for k in range(len(parts) - 1, 0, -1):
        if parts[0] == PACKAGE and module_file(".".join(parts[:k]), src):
            return ".".join(parts[:k])
    return None


@functools.lru_cache(maxsize=None)  # each stage's closure composes the shared configs again
def _config_targets(name: str, conf: Path = ROOT / "conf") -> frozenset[str]:
    """The modules of the ``_target_`` callables config ``name`` can instantiate: those in the sections it reads
    (``pipeline_sections``, e.g. the closed loop's scenarios) and in Hydra's own section (callbacks), resolved, so
    that a target reached through an interpolation (``${scenarios.x.target}``) counts where it is used."""
    cfg = _compose(name, conf)
    found: set[str] = set()
    for section in ["hydra", *(str(s) for s in cfg.get("pipeline_sections", []))]:
        node = OmegaConf.select(cfg, section)
        if OmegaConf.is_config(node):
            found |= targets_in(OmegaConf.to_container(node, resolve=section != "hydra"))  # hydra: runtime resolvers
    return frozenset(m for m in map(target_module, found) if m)


def stage_closure(script: Path) -> tuple[set[Path], set[str]]:
    """The project module files and the conf/ configs a stage runs: its entry point's imports, the modules its
    configs instantiate, and the configs it composes at run time (each with its own targets), to a fixed point."""
    configs, files = {_entry_config_name(script)}, set()
    while True:
        roots = set().union(*(_config_targets(c) for c in configs))
        files = transitive_module_files(roots, entry=script)
        more = set().union(*(composed_config_names(f) for f in files | {script})) - configs
        if not more:
            return files, configs
        configs |= more


def covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(ROOT)
    return any(rel == Path(d) or Path(d) in rel.parents for d in deps)


def test_the_walk_follows_relative_and_function_level_imports(tmp_path):
    """The derivation itself: a relative import inside a function, and `from pkg import module`, are found."""
    pkg = tmp_path / "src" / PACKAGE
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("def f():\n    from .b import g\n    from .. import c\n")
    (pkg / "sub" / "b.py").write_text("g = 1\n")
    (pkg / "c.py").write_text("import smasense.d\n")
    (pkg / "d.py").write_text("")
    files = transitive_module_files({"smasense.sub.a"}, src=tmp_path / "src")
    names = {p.relative_to(tmp_path / "src").as_posix() for p in files}
    assert names == {"smasense/__init__.py", "smasense/sub/__init__.py", "smasense/sub/a.py", "smasense/sub/b.py",
                     "smasense/c.py", "smasense/d.py"}


def test_composed_configs_and_interpolated_targets_are_found(tmp_path):
    """The derivation itself: a config name composed inside a function, and a ``_target_`` reached through an
    interpolation (resolved) or nested in a list, are found; a name held in a variable is not a config."""
    code = tmp_path / "m.py"
    code.write_text("def f(cfg, name):\n    compose_config('train', [])\n    inner_config(cfg, 'export', [])\n"
                    "    compose_config(name)\n    hydra.compose(config_name='ingest')\n")
    assert composed_config_names(code) == {"train", "export", "ingest"}
    (tmp_path / "stage.yaml").write_text("pipeline_sections: [b]\na: {gen: {_target_: smasense.rig.excitation.sine}}\n"
                                         "b: {runs: [{target: '${a.gen}'}]}\n")
    assert _config_targets("stage", tmp_path) == {"smasense.rig.excitation"}  # only through b's interpolation
    assert target_module("smasense.control.controllers.PIFeedforward.step") == "smasense.control.controllers"


@pytest.mark.parametrize("stage", sorted(DVC["stages"]))
def test_each_stage_depends_on_every_project_module_and_config_it_runs(stage):
    spec = DVC["stages"][stage]
    script = _stage_script(spec)
    files, configs = stage_closure(script)
    assert covered(script, spec["deps"]), f"{stage}: dvc.yaml does not depend on its own script {script.name}"
    missing = sorted(str(f.relative_to(ROOT)) for f in files if not covered(f, spec["deps"]))
    assert not missing, f"dvc.yaml stage '{stage}' runs these modules but does not depend on them: {missing}"
    # conf/pipeline.yaml reaches a stage through params.yaml, whose sections dvc.yaml's params track
    conf_files = sorted(f"conf/{c}.yaml" for c in configs)
    missing = [f for f in conf_files if not covered(ROOT / f, spec["deps"])]
    assert not missing, f"dvc.yaml stage '{stage}' composes these configs but does not depend on them: {missing}"


def test_bytecode_caches_are_not_part_of_a_source_dependency():
    """A folder dependency (src/smasense/rig) hashes every file in it; Python's __pycache__ would make a stage
    look changed whenever another interpreter ran the code."""
    from dvc.repo import Repo

    repo = Repo(str(ROOT))
    folder = ROOT / "src" / PACKAGE / "rig"
    assert repo.dvcignore.is_ignored(repo.fs, str(folder / "__pycache__" / "model.cpython-311.pyc"))
    assert not repo.dvcignore.is_ignored(repo.fs, str(folder / "model.py"))
