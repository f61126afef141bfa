"""The store: refusal of another sweep, resume after a kill, one schema for every part file (issue 8)."""

from __future__ import annotations

import pytest

from ionshepherd import sweep as S
from ionshepherd.errors import IonShepherdError

from .helpers import BUDGET, _assert_same_frames, _attitude, _frame, _sweep


def test_store_refuses_another_sweep_and_resume_runs_only_missing(tmp_path):
    sw = _attitude(4, batch_size=4)
    store = tmp_path / "st"
    rep = S.run_sweep_serial(sw, store, progress=False)
    assert rep.n_run == sw.n_cases == 16 and rep.n_failed == 0
    assert len(S.SweepStore(store).parts()) == rep.n_batches == 4
    with pytest.raises(IonShepherdError, match="--resume"):
        S.run_sweep_serial(sw, store, progress=False)
    assert S.run_sweep_serial(sw, store, resume=True, progress=False).n_run == 0
    other = _attitude(4, batch_size=4, outputs=["force_N"])
    with pytest.raises(IonShepherdError, match="different sweep"):
        S.run_sweep_serial(other, store, resume=True, progress=False)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(IonShepherdError, match="not empty"):
        S.run_sweep_serial(sw, tmp_path / "mine", progress=False)
    assert not list((store).glob(".part-*"))  # no temporary file left


def test_killed_run_resumed_equals_a_full_run(tmp_path):
    sw = _attitude(6, batch_size=5)

    class Kill(Exception):
        pass

    def stop(k, n):
        if k == 3:
            raise Kill

    with pytest.raises(Kill):
        S.run_sweep_serial(sw, tmp_path / "killed", progress=False, on_batch=stop)
    assert len(S.SweepStore(tmp_path / "killed").done_ids()) == 15
    rep = S.run_sweep_serial(sw, tmp_path / "killed", resume=True, progress=False)
    assert rep.n_skipped == 15 and rep.n_run == sw.n_cases - 15
    S.run_sweep_serial(sw, tmp_path / "full", progress=False)
    _assert_same_frames(_frame(tmp_path / "killed"), _frame(tmp_path / "full"))


def test_store_with_an_all_null_first_part_reads_with_pyarrow_dataset_and_pandas(tmp_path):
    # the store's documented readers take the first part's schema: every part must type every column alike
    import pandas as pd
    import pyarrow as pa
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq

    force = _sweep([{"key": "pose.position_m[2]", "values": [0.5, 7.0]}], overrides={"target": {"segments": 32}},
                   outputs=["force_N", "momentum_transfer_efficiency", "method", "force_N[2]"], batch_size=1)
    budget = _sweep([{"key": "compensator.area_m2", "values": [-5.0, 50.0]}], command="budget", base=BUDGET,
                    outputs=["impulse_Ns.saved", "thruster_off_altitude_km", "settings.atmosphere"], batch_size=1)
    for sw, name in ((force, "force"), (budget, "budget")):
        store = tmp_path / name
        rep = S.run_sweep_serial(sw, store, progress=False)
        assert rep.n_failed == 1 and rep.n_batches == 2
        schemas = [pq.read_schema(p).remove_metadata() for p in S.SweepStore(store).parts()]
        assert all(s_.equals(schemas[0]) for s_ in schemas), name
        assert not any(pa.types.is_null(f.type) for f in schemas[0]), name
        t = ds.dataset(store, format="parquet").to_table()
        assert t.num_rows == 2
        df = pd.read_parquet(store)
        assert sorted(df["case_id"]) == [0, 1]
        ok = df[df["status"] == "ok"]
        assert ok[sw.outputs[0]].notna().all()
