import pytest

from beans import ContactPair, ContactParams


@pytest.fixture(autouse=True)
def _run_cache_outside_the_tree(tmp_path_factory, monkeypatch):
    """Commands run by a test cache their runs in a fresh temporary folder, not in the working directory."""
    monkeypatch.setenv("BEANCAL_CACHE", str(tmp_path_factory.mktemp("beancal-cache")))


@pytest.fixture
def drop_params():
    """The paper's drop-test settings: only the bean-steel restitution matters, the rest is zero."""
    return ContactParams(bean_bean=ContactPair(0.5, 0.0, 0.0), bean_steel=ContactPair(0.445, 0.0, 0.0))
