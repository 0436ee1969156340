"""deadzone.compare / sweep / montecarlo: tables in memory and the CLI's study folders."""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import deadzone

SHORT = {"case": "flex", "horizon": 3.0}
SWEEP = {
    "name": "sw",
    "case": "flex",
    "condition": "dzcomp",
    "horizon": 2.0,
    "sweep": [{"field": "deadzone.d_plus", "values": [0.1, 0.2, 0.3]}],
}
MC = {
    "name": "mc",
    "case": "flex",
    "condition": ["dz", "dzcomp"],
    "horizon": 2.0,
    "montecarlo": {
        "runs": 6,
        "seed": 3,
        "keep_worst": 1,
        "vary": [{"field": "deadzone.d_plus", "uniform": [0.1, 0.3]}],
    },
}
METRICS = ["rms", "rms_last20", "max_abs", "max_abs_last20", "iae", "ise", "itae",
           "final_dhat_plus", "final_dhat_minus", "min_abs_w"]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def same(a, b):
    """Equal numbers, NaN equal to NaN."""
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_compare_gives_the_six_compensators_with_their_runs(tmp_path):
    c = deadzone.compare(SHORT, out=tmp_path)
    assert len(c) == 6
    # `condition`, as the other studies' rows name it (compare.csv's `compensator`).
    assert c.columns == ["case", "condition", *METRICS, "status", "failure"]
    assert c[0]["condition"] == "no deadzone" and c[4]["condition"] == "adaptive fuzzy, crisp"
    # The runs are there, named by case and condition, and their metrics are the table's.
    r = c.runs["flex: adaptive fuzzy, crisp"]
    assert r.metrics["rms"] == c[4]["rms"] and len(r["t"]) == 3001
    # The ideal inverse (true widths) tracks better than the uncompensated deadzone.
    assert c[2]["rms_last20"] < 0.1 * c[1]["rms_last20"]
    # The folder is the CLI's, and its CSV holds the same numbers.
    assert c.dir == str(tmp_path / "main" / "compare")
    rows = read_csv(tmp_path / "main" / "compare" / "compare.csv")
    assert [row["compensator"] for row in rows] == [row["condition"] for row in c]
    for row, mine in zip(rows, c):
        assert all(same(float(row[m]), mine[m]) for m in METRICS)
    assert any(f.endswith("flex_error.png") for f in c.files)
    # In memory: the same table, nothing written.
    m = deadzone.compare(SHORT)
    assert m.files == [] and m.dir is None
    assert all(same(a[k], b[k]) for a, b in zip(m, c) for k in METRICS)


def test_sweep_in_memory_equals_the_study_folder(tmp_path):
    mem = deadzone.sweep(SWEEP)
    assert mem.columns[:2] == ["index", "deadzone.d_plus"]
    assert mem.columns[2:8] == ["case", "condition", "d_plus", "d_minus", "status", "rms"]
    np.testing.assert_array_equal(mem["index"], [0, 1, 2])
    np.testing.assert_array_equal(mem["deadzone.d_plus"], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(mem["d_plus"], [0.1, 0.2, 0.3])
    disk = deadzone.sweep(SWEEP, out=tmp_path, metric="rms")
    assert disk.dir == str(tmp_path / "sw" / "sweep")
    rows = read_csv(tmp_path / "sw" / "sweep" / "summary.csv")
    assert len(rows) == 3
    for row, a, b in zip(rows, mem, disk):
        assert all(same(a[k], b[k]) for k in METRICS)
        assert all(same(float(row[k]), a[k]) for k in METRICS)
    assert any(f.endswith("sweep_rms.png") for f in disk.files)


def test_sweep_shards_and_resume(tmp_path):
    first = deadzone.sweep(SWEEP, out=tmp_path, shard=(0, 2))
    np.testing.assert_array_equal(first["index"], [0, 2])
    assert first.files == []  # a shard writes records, not the summary
    second = deadzone.sweep(SWEEP, out=tmp_path, shard="1/2", resume=True)
    np.testing.assert_array_equal(second["index"], [1])
    records = tmp_path / "sw" / "sweep" / "runs" / "records.jsonl"
    assert [json.loads(line)["index"] for line in records.read_text().splitlines()] == [0, 1, 2]
    whole = deadzone.sweep(SWEEP, out=tmp_path, resume=True)
    assert len(whole) == 3 and (tmp_path / "sw" / "sweep" / "summary.csv").exists()
    assert sorted(p.name for p in records.parent.iterdir()) == ["records.jsonl"]
    mem = deadzone.sweep(SWEEP)
    assert all(same(a["rms"], b["rms"]) for a, b in zip(whole, mem))
    # The folder holds this study: another one there is refused (a folder error, OSError)
    # unless asked to overwrite.
    other = dict(SWEEP, horizon=1.0)
    with pytest.raises(OSError, match="another study"):
        deadzone.sweep(other, out=tmp_path)
    assert len(deadzone.sweep(other, out=tmp_path, overwrite=True)) == 3


def test_montecarlo_runs_seed_and_statistics(tmp_path):
    mc = deadzone.montecarlo(MC)
    assert len(mc) == 12 and mc.failed == 0
    again = deadzone.montecarlo(MC)
    np.testing.assert_array_equal(mc["d_plus"], again["d_plus"])
    other = deadzone.montecarlo(MC, seed=4)
    assert not np.array_equal(mc["d_plus"], other["d_plus"])
    assert len(deadzone.montecarlo(MC, runs=2)) == 4
    # Draw k runs both conditions with the same drawn width.
    d = mc["deadzone.d_plus"]
    np.testing.assert_array_equal(d[0::2], d[1::2])
    assert ((0.1 <= d) & (d < 0.3)).all()
    # The statistics are the library's (as stats.csv): the mean over the completed runs.
    st = [r for r in mc.stats if r["condition"] == "dzcomp" and r["metric"] == "rms"][0]
    rms = mc["rms"][mc["condition"] == "dzcomp"]
    assert st["n"] == 6 and st["mean"] == pytest.approx(rms.mean(), rel=1e-12)
    assert st["p5"] <= st["median"] <= st["p95"]
    conv = {r["condition"]: r for r in mc.convergence}
    assert conv["dz"]["converged"] is None and 0.0 <= conv["dzcomp"]["converged"] <= 1.0
    # Written as the CLI writes it, with the same records and the summary.
    disk = deadzone.montecarlo(MC, out=tmp_path)
    assert all(same(a[k], b[k]) for a, b in zip(mc, disk) for k in METRICS)
    assert disk.summary.startswith("# Monte Carlo: 6 draws, seed 3")
    # One line a run in the record file, by index, with the table's numbers.
    lines = (tmp_path / "mc" / "montecarlo" / "runs" / "records.jsonl").read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert [r["index"] for r in records] == list(range(12))
    assert all(same(float(r["metrics"][k]), row[k]) for r, row in zip(records, mc) for k in METRICS)
    stats = read_csv(tmp_path / "mc" / "montecarlo" / "stats.csv")
    assert [float(r["mean"]) for r in stats] == pytest.approx([r["mean"] for r in mc.stats], rel=0, nan_ok=True)
    # A shard of the draws, in memory.
    shard = deadzone.montecarlo(MC, shard=(1, 3))
    np.testing.assert_array_equal(shard["index"], [1, 4, 7, 10])
    assert len(shard.stats) == 0  # no summary of a part


def test_a_folder_locked_by_another_process_raises_os_error(tmp_path):
    folder = tmp_path / "sw" / "sweep"
    folder.mkdir(parents=True)
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (folder / ".lock").write_text(f"{other.pid}\n")
        with pytest.raises(OSError, match=rf"another deadzone process \(pid {other.pid}\)"):
            deadzone.sweep(SWEEP, out=tmp_path)
    finally:
        other.kill()
        other.wait()
    # The lock of a process that is gone is taken over.
    assert len(deadzone.sweep(SWEEP, out=tmp_path)) == 3


@pytest.mark.parametrize(
    "study",
    [
        lambda out: deadzone.compare(dict(SHORT, horizon=0.5), out=out),
        lambda out: deadzone.sweep(SWEEP, out=out),
    ],
)
def test_an_out_that_cannot_be_written_raises_os_error(tmp_path, study):
    out = tmp_path / "a_file"
    out.write_text("")
    with pytest.raises(OSError) as info:
        study(out)
    assert str(out) in str(info.value)
    if sys.platform.startswith("linux"):  # the subclass of the I/O error's kind (ENOTDIR)
        assert isinstance(info.value, NotADirectoryError)


def test_a_bad_scenario_raises_value_error_naming_the_field_also_with_out(tmp_path):
    with pytest.raises(ValueError, match=r"sim\.ts: must be finite and > 0"):
        deadzone.sweep(dict(SWEEP, sim={"ts": -1.0}), out=tmp_path)
    assert list(tmp_path.iterdir()) == []  # refused before the folder is made


ARRAY_VARS = ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX",
              "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP", "SGE_TASK_ID", "LSB_JOBINDEX",
              "PBS_ARRAY_INDEX", "PBS_ARRAYID"]


def test_shard_auto_is_the_job_array_task(monkeypatch):
    for v in ARRAY_VARS:
        monkeypatch.delenv(v, raising=False)
    with pytest.raises(ValueError, match="no job array index in the environment"):
        deadzone.montecarlo(MC, shard="auto")
    monkeypatch.setenv("SLURM_ARRAY_TASK_ID", "2")
    monkeypatch.setenv("SLURM_ARRAY_TASK_MIN", "1")
    monkeypatch.setenv("SLURM_ARRAY_TASK_MAX", "3")
    auto = deadzone.montecarlo(MC, shard="auto")
    np.testing.assert_array_equal(auto["index"], deadzone.montecarlo(MC, shard=(1, 3))["index"])
    with pytest.raises(ValueError, match="the job array has 3 tasks"):
        deadzone.montecarlo(MC, shard="auto/4")


def test_tables_convert_to_numpy_and_pandas():
    t = deadzone.sweep(SWEEP)
    a = t.to_numpy()
    assert a.dtype.names == tuple(t.columns)
    assert a["index"].dtype == np.int64 and a["rms"].dtype == np.float64
    assert a["case"].dtype.kind == "U" and a["case"][0] == "flex"
    assert a["failure"].tolist() == ["", "", ""]
    assert t[1:].to_numpy()["index"].tolist() == [1, 2]
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            t.to_pandas()
    else:
        df = t.to_pandas()
        assert list(df.columns) == t.columns and df["rms"].tolist() == list(a["rms"])


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: deadzone.montecarlo(SHORT), "montecarlo"),
        (lambda: deadzone.sweep(SHORT), "sweep"),
        (lambda: deadzone.sweep(SWEEP, shard="2/2"), "shard"),
        (lambda: deadzone.sweep(SWEEP, shard=(0, 0)), "shard"),
        (lambda: deadzone.sweep(SWEEP, metric="rmss"), "metric"),
        (lambda: deadzone.sweep(dict(SWEEP, sweep=[{"field": "deadzone.width", "values": [1.0]}])), "deadzone.width"),
        (lambda: deadzone.montecarlo(dict(MC, montecarlo=dict(MC["montecarlo"], vary=[{"field": "design.lambda", "uniform": [1.0, 2.0]}]))), "montecarlo.vary[0].field"),
        (lambda: deadzone.compare({"plant": {"J": 0.0}}), "plant.J"),
        (lambda: deadzone.sweep(SWEEP, resume=True, overwrite=True), "resume"),
    ],
)
def test_bad_input_raises_value_error_naming_it(call, words):
    with pytest.raises(ValueError) as info:
        call()
    assert words in str(info.value)
