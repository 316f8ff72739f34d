"""The ingest stage over whole folders: outputs, accounting, policies, atomic and repeatable writes."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest
import yaml

from smasense.config import compose_config
from smasense.logs.errors import IngestError
from smasense.logs.ingest import read_interim, run_stage
from smasense.paths import repo_root

from logfiles import CARD, adc_lines, write


def test_interim_outputs_and_accounting(smoke_data):
    root, _ = smoke_data
    report = json.loads((root / "reports" / "ingest.json").read_text())
    assert len(report["files"]) == 6 and report["rejected_files"] == []
    for entry in report["files"]:
        assert entry["rows_in"] == entry["rows_kept"] + entry["rows_quarantined"]
        table, card = read_interim(root / "data" / "interim" / entry["wire"] / f"{entry['run_id']}.parquet")
        assert table.column_names == ["sample", "t_s", "v_V", "i_mA", "d_mm", "segment"]
        assert table.num_rows == entry["rows_kept"] and card["split"] == entry["split"]
        raw_card = yaml.safe_load((root / "data" / "raw" / entry["wire"] / f"{entry['run_id']}.run.yaml").read_text())
        assert card == raw_card
    t = report["totals"]
    assert t["rows_in"] == t["rows_kept"] + t["rows_quarantined"] == 2 * (60 + 10 + 10) * 1000


def _copy_raw(smoke_data, tmp_path):
    root, common = smoke_data
    shutil.copytree(root / "data" / "raw", tmp_path / "data" / "raw")
    return [f"paths.root={tmp_path}", "tracking.enabled=false"]


def _add_bad_file(tmp_path):
    folder = tmp_path / "data" / "raw" / "type1"
    (folder / "broken.csv").write_text("sample,v_adc\n0,1\n")
    card = yaml.safe_load((folder / "type1_val.run.yaml").read_text())
    (folder / "broken.run.yaml").write_text(yaml.safe_dump({**card, "run_id": "broken"}))
    (folder / "orphan.csv").write_text("sample,v_adc,i_adc,laser_adc\n0,1,2,3\n1,1,2,3\n")


def test_fail_policy_lists_every_unusable_file(smoke_data, tmp_path):
    overrides = _copy_raw(smoke_data, tmp_path)
    _add_bad_file(tmp_path)
    with pytest.raises(IngestError) as exc:
        run_stage(compose_config("ingest", overrides))
    msg = str(exc.value)
    assert "2 unusable file(s)" in msg and "broken.csv, line 1: missing column(s) i_adc, laser_adc" in msg
    assert "orphan.csv: missing run card orphan.run.yaml" in msg


def test_skip_policy_quarantines_whole_files_and_keeps_accounting(smoke_data, tmp_path):
    overrides = _copy_raw(smoke_data, tmp_path)
    _add_bad_file(tmp_path)
    report = run_stage(compose_config("ingest", [*overrides, "ingest.on_file_error=skip"]))
    assert {r["file"].rsplit("/", 1)[-1] for r in report["rejected_files"]} == {"broken.csv", "orphan.csv"}
    assert report["totals"]["files_rejected"] == 2 and report["totals"]["files"] == 6
    t = report["totals"]
    assert t["rows_in"] == t["rows_kept"] + t["rows_quarantined"] and t["rows_quarantined"] == 3
    q = (tmp_path / "data" / "interim" / "quarantine" / "type1" / "orphan.csv").read_text()
    assert "file_rejected" in q and "missing run card" in q


def test_rerun_gives_identical_outputs_and_stale_outputs_go(smoke_data, tmp_path):
    overrides = _copy_raw(smoke_data, tmp_path)
    run_stage(compose_config("ingest", overrides))
    interim = tmp_path / "data" / "interim"
    first = {p: p.read_bytes() for p in interim.rglob("*.parquet")}
    (tmp_path / "data" / "raw" / "type2" / "type2_test.csv").unlink()
    (tmp_path / "data" / "raw" / "type2" / "type2_test.run.yaml").unlink()
    run_stage(compose_config("ingest", overrides))
    second = {p: p.read_bytes() for p in interim.rglob("*.parquet")}
    assert set(first) - set(second) == {interim / "type2" / "type2_test.parquet"}
    assert all(second[p] == first[p] for p in second)


def test_interrupted_write_leaves_no_partial_file(smoke_data, tmp_path, monkeypatch):
    overrides = _copy_raw(smoke_data, tmp_path)

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_stage(compose_config("ingest", overrides))
    leftovers = [p for p in (tmp_path / "data").rglob("*") if p.is_file() and "raw" not in p.parts]
    assert leftovers == []


def test_entry_point_reports_bad_input_without_traceback(smoke_data, tmp_path):
    _copy_raw(smoke_data, tmp_path)
    _add_bad_file(tmp_path)
    env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp_path / 'mlflow.db'}"}
    result = subprocess.run([sys.executable, str(repo_root() / "pipelines" / "ingest.py")], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2
    assert "broken.csv, line 1: missing column(s) i_adc, laser_adc" in result.stdout + result.stderr
    assert "Traceback" not in result.stdout + result.stderr


def test_ingest_is_logged_to_mlflow(smoke_data, tmp_path):
    import mlflow

    overrides = [o for o in _copy_raw(smoke_data, tmp_path) if o != "tracking.enabled=false"]
    report = run_stage(compose_config("ingest", overrides))
    run = mlflow.search_runs(experiment_names=["ingest"], output_format="list")[0]
    assert run.data.metrics["total.rows_in"] == report["totals"]["rows_in"]
    assert run.data.metrics["type1_train.rows_kept"] == 60000


def test_repairs_are_warnings_in_the_report_and_mlflow(smoke_data, tmp_path):
    import mlflow

    overrides = [o for o in _copy_raw(smoke_data, tmp_path) if o != "tracking.enabled=false"]
    log = tmp_path / "data" / "raw" / "type1" / "type1_val.csv"
    log.write_bytes(b"\xef\xbb\xbf" + log.read_bytes().replace(b"\n", b"\r\n"))  # a spreadsheet export
    report = run_stage(compose_config("ingest", overrides))
    entry = next(e for e in report["files"] if e["file"].endswith("type1_val.csv"))
    assert entry["rows_quarantined"] == 0
    assert "UTF-8 byte-order mark removed" in entry["warnings"]
    assert any(w.startswith("CRLF line ends on") for w in entry["warnings"])
    run = mlflow.search_runs(experiment_names=["ingest"], output_format="list")[0]
    assert run.data.metrics["type1_val.warnings"] == len(entry["warnings"]) and run.data.metrics["total.warnings"] >= 2
    text = mlflow.artifacts.load_text(run.info.artifact_uri + "/ingest_warnings.txt")
    assert "type1_val.csv: UTF-8 byte-order mark removed" in text


def test_a_wire_whose_every_log_is_now_rejected_keeps_no_stale_output(smoke_data, tmp_path):
    overrides = _copy_raw(smoke_data, tmp_path)
    run_stage(compose_config("ingest", overrides))
    interim = tmp_path / "data" / "interim" / "type2"
    assert list(interim.glob("*.parquet"))
    for log_file in (tmp_path / "data" / "raw" / "type2").glob("*.csv"):  # every type2 log is now unreadable
        log_file.write_bytes(b"\x00\x01 not a log\n")
    report = run_stage(compose_config("ingest", [*overrides, "ingest.on_file_error=skip"]))
    assert {r["wire"] for r in report["rejected_files"]} == {"type2"}
    assert list(interim.glob("*.parquet")) == []  # preprocess must not train on the old outputs


@pytest.mark.parametrize("second", ["b.csv", "a.parquet"])
def test_two_logs_with_one_run_id_are_not_one_silently(tmp_path, second):
    # a run card copied without a new run_id, or a run saved as both CSV and Parquet: the second log's output
    # replaced the first's (the report counted both logs' rows, the interim folder held one)
    import pandas as pd

    data = tmp_path / "data"
    first = write(data, adc_lines(50), card={**CARD, "run_id": "a"}, name="a.csv")
    if second.endswith(".parquet"):  # beside a.csv, it shares its card a.run.yaml
        pd.read_csv(first).iloc[:20].to_parquet(first.with_name(second))
    else:
        write(data, adc_lines(20), card={**CARD, "run_id": "a"}, name=second)
    overrides = [f"paths.root={tmp_path}", "tracking.enabled=false"]
    with pytest.raises(IngestError, match=rf"{second[0]}.run.yaml: run_id 'a' is already the run of a.csv"):
        run_stage(compose_config("ingest", overrides))
    report = run_stage(compose_config("ingest", [*overrides, "ingest.on_file_error=skip"]))
    assert [e["rows_kept"] for e in report["files"]] == [50]
    assert report["rejected_files"][0]["file"].endswith(second) and report["totals"]["rows_kept"] == 50
    table, _ = read_interim(data / "interim" / "type1" / "a.parquet")
    assert table.num_rows == 50


def test_a_log_named_in_capitals_is_read_and_other_files_are_reported(tmp_path):
    # a logger's FAT card writes RUN01.CSV: it was passed over in silence, as was a log saved under another name
    data = tmp_path / "data"
    write(data, adc_lines(30), card={**CARD, "run_id": "RUN01"}, name="RUN01.CSV")
    write(data, adc_lines(20), card={**CARD, "run_id": "run02"}, name="run02.txt")
    # logs in a subfolder (a logger writing a folder a day) were passed over in silence
    write(data / "raw" / "type1" / "2026-12-13", adc_lines(20), card={**CARD, "run_id": "run03"}, name="run03.csv")
    report = run_stage(compose_config("ingest", [f"paths.root={tmp_path}", "tracking.enabled=false"]))
    assert [e["rows_kept"] for e in report["files"]] == [30]
    folder = data / "raw" / "type1"
    day = folder / "2026-12-13" / "raw" / "type1"
    assert [(f["file"], f["reason"].split(":")[0]) for f in report["ignored_files"]] == [
        (str(day / "run03.csv"), "in a subfolder of the wire folder"),
        (str(day / "run03.run.yaml"), "in a subfolder of the wire folder"),
        (str(folder / "run02.run.yaml"), "not a log (.csv, .parquet) nor the run card of one"),
        (str(folder / "run02.txt"), "not a log (.csv, .parquet) nor the run card of one")]
    assert report["totals"]["files_ignored"] == 4


@pytest.mark.parametrize("name, card_run_id, message", [
    (b"run\xb0C.csv", None, r"run\\xb0C.csv: the file name is not UTF-8 text"),
    (b"run\xb0C.csv", "good", r"run\\xb0C.csv: the file name is not UTF-8 text"),
    (b"a" * 220 + b".csv", None, "run_id of 220 bytes: at most 200"),
    (b"run.csv", "b" * 300, "run_id of 300 bytes: at most 200"),
])
def test_a_name_that_cannot_name_an_output_is_a_clear_error(tmp_path, name, card_run_id, message):
    # a file name not UTF-8 escaped as UnicodeEncodeError (ParquetWriter, logging), a long run_id as OSError
    import logging

    card = {**CARD, "run_id": card_run_id} if card_run_id else {k: v for k, v in CARD.items() if k != "run_id"}
    folder = tmp_path / "data" / "raw" / "type1"
    folder.mkdir(parents=True)
    path = os.fsdecode(os.fsencode(folder) + b"/" + name)
    with open(path, "w") as f:
        f.write("\n".join(adc_lines(20)) + "\n")
    with open(path[:-4] + ".run.yaml", "w") as f:
        f.write(yaml.safe_dump(card))
    overrides = [f"paths.root={tmp_path}", "tracking.enabled=false"]
    with pytest.raises(IngestError, match=message) as err:
        run_stage(compose_config("ingest", overrides))
    str(err.value).encode("utf-8")  # printable
    logging.getLogger("test").warning("%s", err.value)
    report = run_stage(compose_config("ingest", [*overrides, "ingest.on_file_error=skip"]))
    assert report["totals"]["files_rejected"] == 1
    json.dumps(report).encode("utf-8")


def test_a_run_id_mlflow_refuses_as_a_name_is_logged_under_a_safe_one(tmp_path):
    # a log named "run01 (1).csv" (a browser's second download) with no run_id in its card: the run id, the file
    # stem, went raw into metric names and MLflow's MlflowException 'Invalid value "run01 (1).rows_kept"' ended
    # the stage
    import mlflow

    from smasense.tracking.mlflow_utils import mlflow_key

    card = {k: v for k, v in CARD.items() if k != "run_id"}
    write(tmp_path / "data", adc_lines(30), card=card, name="run01 (1).csv")
    write(tmp_path / "data", adc_lines(20), card=card, name="run01 [1].csv")
    report = run_stage(compose_config("ingest", [f"paths.root={tmp_path}"]))
    assert sorted(e["run_id"] for e in report["files"]) == ["run01 (1)", "run01 [1]"]  # the report keeps them
    metrics = mlflow.search_runs(experiment_names=["ingest"], output_format="list")[0].data.metrics
    assert metrics[f"{mlflow_key('run01 (1)')}.rows_kept"] == 30
    assert metrics[f"{mlflow_key('run01 [1]')}.rows_kept"] == 20  # distinct names stay distinct


@pytest.mark.parametrize("name", ["run01 (1)", "a#b+c[d],e", "x/../y", "..", "", "näme:1", "ok_name-2.v 3"])
def test_mlflow_key_gives_names_mlflow_takes(name):
    from mlflow.utils.validation import _validate_metric_name, _validate_param_name

    from smasense.tracking.mlflow_utils import mlflow_key

    key = mlflow_key(name)
    _validate_metric_name(key)
    _validate_param_name(key)
    assert (key == name) == (name == "ok_name-2.v 3")  # a valid name is kept as it is
