"""cases/reference/dem/make.py --jobs: the runs go to wallforce.sweep.execute as independent chains, a wall run
after its no-wall twin in the same chain (the wall height is the twin's h_max)."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _make():
    spec = importlib.util.spec_from_file_location("dem_ref_make_jobs", ROOT / "cases" / "reference" / "dem" / "make.py")
    mk = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mk  # the worker processes unpickle run_chain by module name (fork: this state)
    spec.loader.exec_module(mk)
    return mk


def test_a_wall_run_follows_its_twin_in_one_chain():
    mk = _make()
    runs = [("paper_avalanche_18", 1), ("paper_avalanche_22", 1), ("paper_avalanche_18_wall", 1),
            ("regime_av18_H2x", 1), ("paper_steady_32_wall", 1), ("paper_avalanche_18", 2),
            ("paper_avalanche_22_wall", 1), ("paper_avalanche_18_wall", 2)]
    c = mk.chains(runs)
    assert c == [[("paper_avalanche_18", 1), ("paper_avalanche_18_wall", 1)],
                 [("paper_avalanche_22", 1), ("paper_avalanche_22_wall", 1)],
                 [("regime_av18_H2x", 1)],  # its twin avalanche_18_s1 is committed, not requested
                 [("paper_steady_32_wall", 1)],
                 [("paper_avalanche_18", 2), ("paper_avalanche_18_wall", 2)]]
    assert sorted(r for ch in c for r in ch) == sorted(runs)


def test_chains_run_in_worker_processes_and_a_failure_ends_only_its_chain(monkeypatch, tmp_path):
    from wallforce.sweep import execute

    mk = _make()
    calls = []

    def fake_run_one(name, seed, log, redo=False, retabulate=True):
        assert retabulate is False  # the parent tabulates once, not each worker
        if name == "paper_avalanche_22":
            raise RuntimeError("boom")
        calls.append((name, seed))

    monkeypatch.setattr(mk, "run_one", fake_run_one)
    monkeypatch.setattr(mk, "ROOT", tmp_path)  # the log goes to tmp_path/out/dem_ref/log.txt
    tasks = [(i, {"runs": ch}, False) for i, ch in enumerate(
        mk.chains([("paper_avalanche_18", 1), ("paper_avalanche_22", 1), ("paper_avalanche_18_wall", 1),
                   ("paper_avalanche_22_wall", 1)]))]
    rows = execute(tasks, workers=2, fn=mk.run_chain, progress=False)  # worker processes (forked)
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert rows[0]["runs"] == "paper_avalanche_18_s1 paper_avalanche_18_wall_s1"
    assert "paper_avalanche_22 s1: boom" in rows[1]["error"] and rows[1]["runs"] == ""


def test_runs_name_seed_picks_that_seed_only(monkeypatch):
    mk = _make()
    calls = []
    monkeypatch.setattr(mk, "run_one", lambda n, s, log, redo=False, retabulate=True: calls.append((n, s)))
    mk.main(["--seeds", "1", "2", "--runs", "paper_avalanche_18:2", "paper_steady_24_wall"])
    assert calls == [("paper_avalanche_18", 2), ("paper_steady_24_wall", 1), ("paper_steady_24_wall", 2)]
