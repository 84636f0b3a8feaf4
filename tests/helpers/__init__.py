"""Test helpers importable by module path (the framework imports pair functions by module path
to cache the loops it generates, so test pair functions cannot live in a test file's locals)."""
