"""The report stage and what it stands on: metrics exist whatever figures are drawn."""

from __future__ import annotations

import json


def test_optional_figures_never_decide_whether_a_metric_exists(smoke_data):
    """The smoke data is simulated with simulate.figures=false; the isobaric calibration error, which the
    report states, is still measured."""
    root, _ = smoke_data
    sim = json.loads((root / "reports" / "simulate.json").read_text())
    assert 0.0 < sim["isobaric_max_error_K"] < 10.0
    assert 0.0 <= sim["isobaric_max_recoverable_strain_error"] < 0.05
    assert not (root / "reports" / "figures" / "simulate" / "isobaric.png").exists()


def _readme_block(text: str) -> str:
    from smasense.report import README_BEGIN, README_END

    assert text.count(README_BEGIN) == 1 and text.count(README_END) == 1, "README lost its results markers"
    return text.split(README_BEGIN, 1)[1].split(README_END, 1)[0].strip("\n")


def test_readme_results_are_what_the_committed_reports_hold():
    """README's results table is regenerated from reports/*.json; any figure typed or left stale there differs."""
    from omegaconf import OmegaConf

    from smasense.config import compose_config
    from smasense.paths import repo_root
    from smasense.report import results_table

    root = repo_root()
    tolerance = OmegaConf.to_container(compose_config("report").export.tolerance_mm, resolve=True)
    assert _readme_block((root / "README.md").read_text()) == results_table(root / "reports", tolerance), \
        "README's results differ from reports/: run `python pipelines/report.py` (or dvc repro report)"


def test_no_measured_table_outside_the_generated_block():
    """A hand-typed 'measured' table or real-time claim outside the generated block is the defect this guards."""
    import re

    from smasense.paths import repo_root
    from smasense.report import README_BEGIN, README_END

    text = (repo_root() / "README.md").read_text()
    outside = text.split(README_BEGIN, 1)[0] + text.split(README_END, 1)[1]
    outside = re.sub(r"```.*?```", "", outside, flags=re.S)  # commands, not claims
    headers = re.findall(r"^(\|[^\n]*\|)\n\|[-:| ]+\|$", outside, flags=re.M)  # a table's header row
    assert not [h for h in headers if re.search(r"\bmeasured\b", h, flags=re.I)], headers
    assert not re.findall(r"\d[\d.,–-]*\s*x real time", outside)


def test_the_report_stage_rewrites_only_between_the_markers(tmp_path):
    from smasense.report import README_BEGIN, README_END, write_readme_block

    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n{README_BEGIN}\nold 1.23 mm\n{README_END}\nafter\n")
    assert write_readme_block(readme, "| new | 4.56 mm |")
    assert readme.read_text() == f"# title\n\nbefore\n{README_BEGIN}\n| new | 4.56 mm |\n{README_END}\nafter\n"
    bare = tmp_path / "other.md"
    bare.write_text("no markers\n")
    assert not write_readme_block(bare, "x") and bare.read_text() == "no markers\n"


def test_the_report_stage_writes_report_and_readme_block_from_reports(tmp_path):
    """The stage on the committed reports (no figures drawn, as with simulate.figures=false): REPORT.md names the
    model, links no figure that is not there, and the README copy's block is refreshed."""
    import shutil

    from omegaconf import OmegaConf

    from smasense.config import compose_config
    from smasense.paths import repo_root
    from smasense.report import README_BEGIN, README_END, results_table, run_stage

    root = repo_root()
    shutil.copytree(root / "reports", tmp_path / "reports", ignore=shutil.ignore_patterns("figures", "plots"))
    card = tmp_path / "models" / "type1" / "nn10" / "model_card.json"
    card.parent.mkdir(parents=True)
    card.write_text(json.dumps({"mlflow_run_id": "abc", "metrics": {"val_rmse_mm": 0.01}}))
    onnx = tmp_path / "models" / "exports" / "type1" / "nn10" / "model.onnx"
    onnx.parent.mkdir(parents=True)
    onnx.write_bytes(b"onnx")
    (tmp_path / "README.md").write_text(f"# x\n{README_BEGIN}\nstale 9.99 mm\n{README_END}\n")
    cfg = compose_config("report", [f"paths.root={tmp_path}"])
    named = run_stage(cfg)
    assert named["model_card_mlflow_run_id"] == "abc"
    report = (tmp_path / "reports" / "REPORT.md").read_text()
    assert "figures/simulate/isobaric.png" not in report and "isobaric calibration within" in report
    tolerance = OmegaConf.to_container(cfg.export.tolerance_mm, resolve=True)
    assert _readme_block((tmp_path / "README.md").read_text()) == results_table(tmp_path / "reports", tolerance)


def _partial_reports(tmp_path):
    """The committed reports as a smoke run with fewer models and wires would leave them."""
    import shutil

    from smasense.paths import repo_root

    reports = tmp_path / "reports"
    shutil.copytree(repo_root() / "reports", reports, ignore=shutil.ignore_patterns("figures", "plots"))
    table1 = json.loads((reports / "table1.json").read_text())
    table1["rows"] = [r for r in table1["rows"] if r["name"] in ("nn01", "nn10")]
    (reports / "table1.json").write_text(json.dumps(table1))
    cross = json.loads((reports / "crosswire.json").read_text())
    cross["per_wire"] = {w: m for w, m in cross["per_wire"].items() if w != table1["wire"]}
    (reports / "crosswire.json").write_text(json.dumps(cross))
    return reports, table1["wire"]


def test_the_results_table_names_what_the_reports_lack_and_renders_the_rest(tmp_path):
    from omegaconf import OmegaConf

    from smasense.config import compose_config
    from smasense.report import results_table

    reports, wire = _partial_reports(tmp_path)
    tolerance = OmegaConf.to_container(compose_config("report").export.tolerance_mm, resolve=True)
    block = results_table(reports, tolerance)
    assert "NN5 (Table 1 has nn01, nn10)" in block and "NN8 (Table 1 has nn01, nn10)" in block
    assert f"NN10 on {wire} in the crosswire report" in block
    assert "| recurrent against simple H1 (NN10 vs NN8) | not in these reports (NN8 and NN10 needed) |" in block
    assert "| simulator throughput (one core) |" in block  # the rest renders


def test_the_report_stage_stops_clearly_without_the_reported_model(tmp_path):
    import pytest

    from smasense.config import compose_config
    from smasense.errors import SmasenseError
    from smasense.report import run_stage

    reports, wire = _partial_reports(tmp_path)
    cfg = compose_config("report", [f"paths.reports={reports}", f"paths.models={tmp_path / 'models'}",
                                    f"paths.root={tmp_path}"])
    with pytest.raises(SmasenseError, match=r"nn10/model_card.json: missing: the reported model"):
        run_stage(cfg)


def test_a_failed_fit_is_never_a_plain_number_in_the_results_block():
    from smasense.report import _val_mm

    rows = {"nn05": {"val_rmse_mm": 0.0683, "verdict": {"passed": False}},
            "nn10": {"val_rmse_mm": 0.0274, "verdict": {"passed": True}}}
    assert _val_mm(rows, "nn05") == "0.0683 (a failed fit: not below the R and P line)"
    assert _val_mm(rows, "nn10") == "0.0274"
