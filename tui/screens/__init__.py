"""Screens of the TUI: config editing, run monitor, results."""
