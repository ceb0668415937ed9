"""Sub-commands of the executive CLI (see executive/cli.py)."""
