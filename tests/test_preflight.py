"""`make run` says at its start, once, what a missing Cortex-M7 toolchain costs and the command that adds it."""

from __future__ import annotations

import re

import yaml

from smasense import preflight
from smasense.paths import repo_root
from smasense.profiling import cortex_m7


def _params(tmp_path, enabled):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"export": {"mcu": {"enabled": enabled}}}))
    return path


def test_without_the_toolchain_the_run_starts_by_saying_so_with_the_command(tmp_path, monkeypatch):
    monkeypatch.setattr(cortex_m7.shutil, "which", lambda name: None)   # no arm-none-eabi-gcc on the PATH
    status, message = preflight.toolchain_notice(_params(tmp_path, "auto"))
    assert status == 0 and "MAC-based ESTIMATES" in message and "apt-get install -y gcc-arm-none-eabi" in message
    assert "unicorn" not in message   # only what is missing (unicorn is installed with the project)
    status, message = preflight.toolchain_notice(_params(tmp_path, True))  # export would fail after an hour
    assert status == 2 and cortex_m7.TOOLCHAIN_INSTALL in message
    assert preflight.toolchain_notice(_params(tmp_path, False)) == (0, None)  # estimates asked for
    monkeypatch.setattr(cortex_m7, "toolchain_available", lambda: True)
    assert preflight.toolchain_notice(_params(tmp_path, "auto")) == (0, None)


def test_a_missing_unicorn_is_named_with_the_command_that_adds_it(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_unicorn(name, *args, **kwargs):
        if name == "unicorn":
            raise ImportError("no unicorn")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(cortex_m7.shutil, "which", lambda name: "/usr/bin/" + name)   # the compiler is there
    monkeypatch.setattr(builtins, "__import__", no_unicorn)
    status, message = preflight.toolchain_notice(_params(tmp_path, "auto"))
    assert status == 0 and "the unicorn package" in message and cortex_m7.UNICORN_INSTALL in message
    assert "apt-get" not in message


def test_make_run_checks_before_dvc_repro():
    recipe = re.search(r"^run:.*\n((?:\t.*\n)+)", (repo_root() / "Makefile").read_text(), re.M).group(1)
    lines = [line.strip() for line in recipe.splitlines()]
    assert any("smasense.preflight" in line for line in lines[:lines.index("$(BIN)/dvc repro")])
