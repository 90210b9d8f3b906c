"""Experiment variants for the commands that sweep settings (compare, convergence)."""

from __future__ import annotations


def with_overrides(exp, updates: dict):
    """A copy of the experiment ``exp`` with dotted keys replaced, validated again.

    Parameters
    ----------
    exp : vbfmu.config.Experiment
    updates : dict
        ``{"master.step": 5e-4, "time.t_end": 2.0, ...}``; a value ``None`` removes the key.

    Raises
    ------
    ConfigError
        The variant is not a valid experiment (names the file and the key).
    """
    from ..config.loader import drop_none, validate_experiment

    data = exp.model_dump(exclude_none=False)
    data.pop("source", None)
    for key, value in updates.items():
        node = data
        *path, last = key.split(".")
        for p in path:
            if node.get(p) is None:
                node[p] = {}
            node = node[p]
        if value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return validate_experiment(drop_none(data), exp.source or "<experiment>")
