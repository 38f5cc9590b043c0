"""A dask.distributed LocalCluster runs the batch and the score unchanged (client.get_executor()).

Slow (starts two worker processes): about 10-30 s on this machine.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from analysis.batch import evaluate_batch  # noqa: E402
from analysis.scoring import score_design  # noqa: E402
from tendon_model.design import GripperDesign  # noqa: E402

pytestmark = pytest.mark.slow

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit" / "analysis"))
from analysis_fakes import quadratic  # noqa: E402


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        ) as cluster,
        Client(cluster) as c,
    ):
        # the test helpers live in the tests folder: make the workers find them too
        here = str(Path(__file__).resolve().parents[1] / "unit" / "analysis")
        c.run(lambda: sys.path.insert(0, here) if here not in sys.path else None)
        yield c


def test_batch_on_dask_equals_process_pool(client, tmp_path):
    X = np.random.default_rng(0).random((16, 3))
    y_pool = evaluate_batch(quadratic, X, workers=2, progress=False)
    y_dask = evaluate_batch(
        quadratic, X, executor=client.get_executor(), progress=False, out=tmp_path / "rows.csv"
    )
    np.testing.assert_array_equal(y_dask, y_pool)
    assert len((tmp_path / "rows.csv").read_text().splitlines()) == 17


def test_score_on_dask_equals_process_pool(client):
    d = GripperDesign.paper_optimum()
    objs = ["box:50x10", "cyl:20"]
    a = score_design(d, objs, trials=2, seed=7, workers=2)
    b = score_design(d, objs, trials=2, seed=7, executor=client.get_executor())
    assert a.to_dataframe().equals(b.to_dataframe())
    np.testing.assert_equal(a.score, b.score)  # NaN == NaN here: a design with invalid trials
    assert a.score_valid_trials == b.score_valid_trials
