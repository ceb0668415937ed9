"""Tests of the run log (executive/runlog) and `executive replay`."""
