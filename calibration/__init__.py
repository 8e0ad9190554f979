"""The calibration workflow: the embedded paper data, settings by dotted keys, and the `beancal` command.

It composes beans, rigs and rsm; nothing imports it.
"""
