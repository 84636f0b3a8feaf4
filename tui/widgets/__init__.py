"""Widgets of the TUI: plugin picker, generated forms, progress panel, plots."""
