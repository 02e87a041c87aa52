"""Threads sharing one model: each run gives its serial answer, and stdout survives."""

from __future__ import annotations

import os
import signal
import threading

import numpy as np

from turbine_sym import ESCSettings, build_model, simulate_esc

#: Rounds of four threads, each on a model no run has used yet (its CasADi functions are
#: built and cached while the threads race).
ROUNDS = 4


def test_threads_sharing_a_model_get_the_serial_answers(
    turbine, K_star, capfd, monkeypatch, tmp_path
):
    monkeypatch.setenv("TURBINE_SYM_CACHE", str(tmp_path))
    fast = ESCSettings(horizon=3000.0, method="fast")
    cvodes = ESCSettings(horizon=3000.0, psi_deg=20.0)
    runs = [fast, fast, fast, cvodes]
    serial = build_model(turbine)
    expected = [simulate_esc(serial, settings, K_star=K_star).K_tilde for settings in runs]
    handler = signal.getsignal(signal.SIGINT)
    for _ in range(ROUNDS):
        shared = build_model(turbine)
        results: list[object] = [None] * len(runs)
        start = threading.Barrier(len(runs))

        def run(i: int, settings: ESCSettings, shared=shared, results=results, start=start):
            start.wait()
            try:
                results[i] = simulate_esc(shared, settings, K_star=K_star).K_tilde
            except Exception as err:  # returned to the test's thread, which checks it
                results[i] = err

        threads = [threading.Thread(target=run, args=item) for item in enumerate(runs)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        for got, want in zip(results, expected, strict=True):
            assert isinstance(got, np.ndarray), got
            assert np.array_equal(got, want)
    assert signal.getsignal(signal.SIGINT) is handler  # threads never install handlers
    capfd.readouterr()
    os.write(1, b"stdout still reaches its file\n")
    os.write(2, b"stderr too\n")
    out, err = capfd.readouterr()
    assert out == "stdout still reaches its file\n" and err == "stderr too\n"
