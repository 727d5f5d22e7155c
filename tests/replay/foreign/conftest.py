"""The simulated streams of the foreign-reader tests (tests/formats/conftest.py)."""

from tests.formats.conftest import make_motion, motion  # noqa: F401 - fixtures
