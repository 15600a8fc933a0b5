"""Performance measurements (run with ``make bench``); not part of the test suite."""
