import pytest

from beans import ContactPair, ContactParams


@pytest.fixture
def drop_params():
    """The paper's drop-test settings: only the bean-steel restitution matters, the rest is zero."""
    return ContactParams(bean_bean=ContactPair(0.5, 0.0, 0.0), bean_steel=ContactPair(0.445, 0.0, 0.0))
