"""What sedtrack reads and writes: file names, tables and their columns, units, the TOML
readers, ``experiment.toml``, safe writes and stamps, and the quality bits of the tables.

The bottom of the experiment side: it imports no other part of sedtrack, so every stage
can read and write the same files the same way (docs/architecture.md, docs/files.md).
"""
