"""Suite-wide set-up.

The tests interrupt child processes with SIGINT, as a user's Ctrl-C would. A suite started in the
background by a shell without job control (``./scripts/test &`` in a script) inherits SIGINT
ignored, and an ignored signal stays ignored across exec: every node, sweep and launcher under
test would then ignore Ctrl-C, rightly so, and the interrupt tests would fail for a reason that
is not theirs. Python's own handler is put back here; a handled signal is reset to its default
on exec, so the children start as they would from a terminal.
"""
import signal

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
