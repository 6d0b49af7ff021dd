"""Ctrl-C ends a run of thermoreg.cosim after its current step, with the rows so far kept on
the KeyboardInterrupt, the FMUs terminated, and the interpreter still usable.

Each test runs a child interpreter whose run would take hours (stop = 1e7 s at 1 ms), so a
SIGINT that does not stop it makes the child miss the test's timeout: the test can fail.
The child's signalling thread sends one SIGINT, and another only if the call has not
returned RESEND seconds later: a SIGINT that lands in Python's own bytecode just before the
call enters the master raises there, without rows, and the child calls again. pandas is
imported before, so that nothing slow runs between the master's return and the child's
report, where a second SIGINT would land in Python code.
"""

import subprocess
import sys
import textwrap

import pytest

CHILD = textwrap.dedent(
    """
    import os, signal, sys, threading
    import pandas
    import thermoreg

    RESEND = 10.0
    returned = threading.Event()

    def interrupt_until_returned():
        # The first SIGINT after the master started its run stops it; the master looks
        # every 50 ms, so the call returns well within RESEND.
        returned.wait(0.5)
        while not returned.is_set():
            os.kill(os.getpid(), signal.SIGINT)
            returned.wait(RESEND)

    threading.Thread(target=interrupt_until_returned, daemon=True).start()
    for attempt in range(100):
        try:
            thermoreg.cosim("thermoregulator", stop=1e7, step=1e-3, output_interval=0.5,
                            interface=sys.argv[1], dataframe=sys.argv[2] == "frame")
        except KeyboardInterrupt as e:
            if not hasattr(e, "result"):
                continue  # raised in Python before the master started: call again
            returned.set()
            r = e.result
            if sys.argv[2] == "frame":
                print("FRAME", len(r), r["time"].iloc[-1], float(r["plant.T"].iloc[-1]))
            else:
                print("ROWS", len(r), r.time[-1], r.interrupted_at, float(r["plant.T"][-1]))
            break
        else:
            returned.set()
            print("RETURNED WITHOUT INTERRUPTION")
            sys.exit(1)
    else:
        print("NEVER INTERRUPTED DURING A RUN")
        sys.exit(1)
    # The interpreter and the package go on working after the interruption.
    r = thermoreg.cosim("thermoregulator", stop=0.01, step=1e-3)
    print("AFTER", len(r), r.interrupted_at)
    """
)


def run_child(*args):
    # 120 s: the child needs about a second; a run that ignores SIGINT would take hours.
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *args], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout.split("\n")


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_ctrl_c_stops_the_run_and_keeps_the_rows(interface):
    rows_line, after_line = run_child(interface, "result")[:2]
    kind, rows, last, interrupted_at, t_core = rows_line.split()
    assert kind == "ROWS"
    # The row at t = 0 is always there; the run stopped long before its stop time.
    assert int(rows) >= 1
    assert 0.0 <= float(last) < 1e7
    # The summary says where the run stopped: at or after the last row (rows every 0.5 s).
    assert float(interrupted_at) >= float(last)
    assert float(interrupted_at) - float(last) <= 0.5 + 1e-9
    assert 0.0 < float(t_core) < 100.0
    assert after_line.split() == ["AFTER", "11", "None"]


def test_ctrl_c_with_dataframe_keeps_a_dataframe():
    frame_line = run_child("cs", "frame")[0]
    kind, rows, last, t_core = frame_line.split()
    assert kind == "FRAME"
    assert int(rows) >= 1 and 0.0 <= float(last) < 1e7
