"""Paths of the source and build trees (ctest sets them; run alone, they are guessed)."""

import os
import pathlib

import pytest

SOURCE = pathlib.Path(os.environ.get("NB_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BUILD = pathlib.Path(os.environ.get("NB_BUILD_DIR", SOURCE / "build"))


@pytest.fixture
def source():
    return SOURCE


@pytest.fixture
def write(tmp_path):
    """write(name, text) -> path of a file in a fresh temporary folder."""
    def _write(name, text):
        p = tmp_path / name
        p.write_text(text)
        return str(p)
    return _write
