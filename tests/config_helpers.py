"""Shared assertion for bad experiment input: one ConfigError line naming file and key."""

import pytest

from vbfmu.config import load_experiment
from vbfmu.errors import ConfigError


def assert_config_error(path, key, words) -> str:
    """Load ``path`` and assert it fails with one line that starts with the file name,
    names ``key`` (``ConfigError.key``) and contains ``words``; return the message."""
    with pytest.raises(ConfigError) as ei:
        load_experiment(path)
    msg = str(ei.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    assert ei.value.key == key, msg
    assert words in msg, msg
    return msg
