import signal

import matplotlib

matplotlib.use("Agg")

# A shell without job control starts a background command (`pytest &` in a script, a
# subshell's `&`) with SIGINT ignored, and every child inherits that: the tests that press
# Ctrl-C on the CLI then fail (an in-process SIGINT does nothing) or pass without checking
# anything (the child ignores it and finishes). Python's own handler here makes the children
# start with the default disposition again (a handler is reset at exec; SIG_IGN is not).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
