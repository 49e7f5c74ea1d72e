"""Long calls release the GIL: while `mc` runs in one thread, another Python thread runs.

With the GIL held through the call, the main thread could not wake from its short sleep
until the study had finished (about a second here, 20x the sleep), so it would find the
worker thread done; with the GIL released it finds the worker still inside the call."""

import threading
import time

import towed_tma as tt


def test_mc_releases_the_gil():
    started = threading.Event()
    result = {}

    def work():
        started.set()
        result["study"] = tt.mc(runs=400, filters=["ekf", "ukf", "gsckf"], threads=1)

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    time.sleep(0.05)
    alive_during_call = t.is_alive()
    t.join()
    assert alive_during_call
    assert result["study"].runs == range(400)
