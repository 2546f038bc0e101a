"""The command line: `demcal` and its subcommands."""

from orchestrator.cli.commands import main

__all__ = ["main"]
