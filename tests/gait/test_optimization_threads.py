"""optimize_gait off the main thread (a Dask worker's task thread): signals are not its to
handle there, so it must neither raise on installing a handler nor on restoring one."""

from __future__ import annotations

import signal
import threading

import pytest

import pedexo


def test_optimize_gait_in_a_worker_thread():
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    model = pedexo.BipedModel.from_child(child, fit)
    before = signal.getsignal(signal.SIGINT)
    raised: list[BaseException] = []

    def work() -> None:
        try:
            pedexo.optimize_gait(model, child, fit=fit, max_iter=1)
        except BaseException as error:
            raised.append(error)

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    # one IPOPT iteration does not converge: the solver's failure, not a signal error
    assert len(raised) == 1 and isinstance(raised[0], pedexo.SolverError), raised
    assert signal.getsignal(signal.SIGINT) is before


if __name__ == "__main__":
    pytest.main([__file__])
