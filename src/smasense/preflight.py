"""``python -m smasense.preflight``: what ``make run`` says before ``dvc repro`` starts, once.

- params.yaml differs from conf/pipeline.yaml (:func:`smasense.config.main`);
- without ``arm-none-eabi-gcc`` or unicorn the export stage cannot emulate the Cortex-M7, so Table 1's embedded
  column holds MAC-based estimates (marked ``*`` there): say so now, with the command that adds the toolchain,
  rather than let a long run end with estimates nobody asked for. With ``export.mcu.enabled: true`` the export
  stage would fail on it, so the run stops here instead.
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml


def toolchain_notice(params_file: Path) -> tuple[int, str | None]:
    """``(exit status, message)`` for the Cortex-M7 toolchain under the pipeline parameters ``params_file``."""
    from smasense.profiling import cortex_m7

    if cortex_m7.toolchain_available():
        return 0, None
    params = yaml.safe_load(Path(params_file).read_text()) if Path(params_file).is_file() else {}
    enabled = ((params or {}).get("export") or {}).get("mcu", {}).get("enabled", "auto")
    if enabled is False:
        return 0, None  # estimates asked for
    if enabled is True:
        return 2, f"error: export.mcu.enabled is true but {cortex_m7.missing_toolchain_message()}."
    missing = cortex_m7.missing_parts()
    return 0, (f"note: {' and '.join(what for what, _ in missing)} missing, so this run cannot emulate the Cortex-M7: "
               "Table 1's embedded column will hold MAC-based ESTIMATES (marked *), not emulated measurements, and "
               "reports/mcu_profile.json says why.\n"
               + "".join(f"  To measure them, add {what} first:  {command}\n" for what, command in missing).rstrip("\n"))


def main() -> int:
    from smasense import config
    from smasense.paths import repo_root

    config.main()
    status, message = toolchain_notice(repo_root() / "params.yaml")
    if message:
        print(message, file=sys.stderr if status else sys.stdout)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
