"""Tests of the executive package."""
